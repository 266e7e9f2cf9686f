//! The checks each fuzz target runs on one input, shared with the corpus
//! replay in `cargo test` (crates/tela-cli/tests/fuzz_corpus.rs includes this
//! file). Any input must give a value or an error, never a panic; what is
//! accepted must also hold together (the asserts below).

use tela::{Checkpoint, Precision, Scene, Simulation};
use tela_render::{Bounds, Camera, View};

/// Scenes with at most this many points are also built and stepped.
const BUILD_POINTS: usize = 256;

/// The scene parser and its validation: a valid scene writes itself back as
/// TOML that parses to the same scene; a small one builds and takes a step.
pub fn scene(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(scene) = Scene::parse(text, "fuzz", "fuzz") else { return };
    let toml = scene.to_toml();
    let back = Scene::parse(&toml, "fuzz (written back)", "fuzz").expect("a valid scene's TOML parses back");
    assert_eq!(back.to_toml(), toml, "the TOML round trip changed the scene");
    if scene.points() <= BUILD_POINTS && scene.resolved_colliders().len() <= 8 {
        let _ = tela::estimate_stability(&scene, scene.solver.integrator);
        let mut one = scene.clone();
        one.solver.substeps = 1;
        let mut sim = Simulation::cpu(&one, Precision::F64);
        sim.step_frame().expect("the CPU backend steps any valid scene");
        let _ = sim.metrics().expect("metrics of any state");
    }
}

/// FNV-1a 64, the checkpoint's checksum.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3))
}

/// The checkpoint reader. An input whose first byte is odd is read as is; an
/// even one gets a correct checksum first, so that mutations reach the
/// header, scene and state behind it. What is read writes back to the same
/// bytes, and its state fits a simulation of its scene.
pub fn checkpoint(data: &[u8]) {
    let Some((&mode, rest)) = data.split_first() else { return };
    let mut bytes = rest.to_vec();
    if mode % 2 == 0 && bytes.len() >= 8 {
        let n = bytes.len() - 8;
        let sum = fnv1a(&bytes[..n]);
        bytes[n..].copy_from_slice(&sum.to_le_bytes());
    }
    match Checkpoint::from_bytes(&bytes, "fuzz") {
        Ok(ck) => {
            let again = ck.to_bytes();
            let back = Checkpoint::from_bytes(&again, "fuzz (written back)").expect("a checkpoint written reads back");
            assert!(back.to_bytes() == again, "a checkpoint read back writes other bytes");
            if ck.scene.points() <= BUILD_POINTS {
                let mut sim = Simulation::cpu(&ck.scene, ck.settings.precision);
                sim.set_state(&ck.state).expect("a checkpoint's state fits its scene");
            }
        }
        Err(e) => assert!(e.to_string().contains("fix:"), "an error without a fix: {e}"),
    }
}

/// The `--view` and camera parser (tela_render's `View: FromStr`): what it
/// accepts names itself back (`View::name`) and frames a camera.
pub fn view(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(view) = text.parse::<View>() else { return };
    assert_eq!(view.name().parse::<View>(), Ok(view), "a view's name parses back to it");
    let mut bounds = Bounds::EMPTY;
    bounds.include([-0.5, 0.0, -0.5].into());
    bounds.include([0.5, 1.0, 0.5].into());
    let _ = Camera::framing(view, &bounds, 16.0 / 9.0);
}

/// The `--size` parser (tela_render's `parse_size`): what it accepts is within
/// the limits and writes back as `WxH` to the same size; what it refuses says
/// how to write one.
pub fn size(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match tela_render::parse_size(text) {
        Ok((w, h)) => {
            let max = tela_render::MAX_IMAGE_SIDE;
            assert!((1..=max).contains(&w) && (1..=max).contains(&h), "{text:?} gave {w}x{h}");
            assert_eq!(tela_render::parse_size(&format!("{w}x{h}")), Ok((w, h)), "{w}x{h} does not parse back");
        }
        Err(e) => assert!(e.contains("WIDTHxHEIGHT"), "an error without the form to use: {e}"),
    }
}
