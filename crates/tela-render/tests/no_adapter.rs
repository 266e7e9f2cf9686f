//! Without an adapter the renderer returns an error that says how to get one (no panic).
//! Its own test binary: it changes the process environment.

#[test]
fn missing_adapter_is_an_error_naming_the_fix() {
    if cfg!(target_os = "macos") {
        return; // Metal exists there; the point is an adapter-less system.
    }
    // A backend this system does not have: no adapter can be found.
    // This binary has no other test or thread reading the environment.
    std::env::set_var("WGPU_BACKEND", "metal");
    let e = match tela_render::Renderer::headless(32, 32) {
        Ok(_) => panic!("a renderer was made with WGPU_BACKEND=metal on a system without Metal"),
        Err(e) => e,
    };
    let msg = e.to_string();
    assert!(matches!(e, tela_render::RenderError::NoAdapter(_)), "{msg}");
    assert!(msg.contains("mesa-vulkan-drivers"), "{msg}");
}
