//! Every WGSL module parses and validates with naga on the CPU alone, and each
//! uniform/storage struct has the byte size of its `#[repr(C)]` Rust mirror.

use tela_render::{shaders, WGSL_SIZES};

fn validate(name: &str, src: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::empty())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: {e:?}"));
    module
}

#[test]
fn every_shader_validates_with_naga() {
    for (name, src) in shaders::ALL {
        validate(name, src);
    }
}

#[test]
fn wgsl_structs_match_their_rust_mirrors() {
    for &(file, ty, rust_size) in WGSL_SIZES {
        let src = if file == "common.wgsl" {
            shaders::COMMON
        } else {
            shaders::ALL.iter().find(|(n, _)| *n == file).unwrap().1
        };
        let module = validate(file, src);
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let (handle, _) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(ty))
            .unwrap_or_else(|| panic!("{file} has no struct {ty}"));
        assert_eq!(
            layouter[handle].size as usize, rust_size,
            "{file}: struct {ty} is {} bytes in WGSL, {rust_size} in Rust",
            layouter[handle].size
        );
    }
}
