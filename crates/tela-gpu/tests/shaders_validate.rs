//! Every WGSL file is parsed and validated by naga on the CPU alone (no
//! device), as composed into the modules the solver compiles; the host
//! mirrors of the uniform and storage structs have naga's sizes; and the
//! enums' named constants have the same values on both sides.

use tela_gpu::{
    shader_source, ColliderRecord, FamilyGpu, MetricsPartial, Params, Step, RESPONSE_PROJECT, RESPONSE_RAY_SPHERE,
    RESPONSE_REFLECT, SHADER_FILES, SHADER_MODULES, SHAPE_BOX, SHAPE_CAPSULE, SHAPE_PLANE, SHAPE_SPHERE,
};

fn parse_and_validate(name: &str) -> naga::Module {
    let source =
        shader_source(name).unwrap_or_else(|| panic!("module {name} lists a file that SHADER_FILES does not have"));
    let module = naga::front::wgsl::parse_str(&source)
        .unwrap_or_else(|e| panic!("{name}: WGSL does not parse:\n{}", e.emit_to_string(&source)));
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: naga rejects the module:\n{}", e.emit_to_string(&source)));
    module
}

fn struct_size(module: &naga::Module, name: &str) -> u32 {
    let found = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(name));
    match found {
        Some((_, t)) => match &t.inner {
            naga::TypeInner::Struct { span, .. } => *span,
            other => panic!("{name} is not a struct: {other:?}"),
        },
        None => panic!("no struct {name} in the module"),
    }
}

#[test]
fn every_wgsl_module_parses_and_validates() {
    for (name, _) in SHADER_MODULES {
        let module = parse_and_validate(name);
        assert!(!module.entry_points.is_empty(), "{name} has no entry point");
        for ep in &module.entry_points {
            assert_eq!(ep.workgroup_size, [16, 16, 1], "{name}::{} must be @workgroup_size(16, 16, 1)", ep.name);
        }
    }
}

#[test]
fn every_wgsl_file_is_in_a_module_and_on_disk() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/shaders");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .expect("src/shaders exists")
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .filter(|n| n.ends_with(".wgsl"))
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = SHADER_FILES.iter().map(|(n, _)| n.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed, "SHADER_FILES must list every .wgsl file in src/shaders");
    for (file, _) in SHADER_FILES {
        assert!(
            SHADER_MODULES.iter().any(|(_, files)| files.contains(file)),
            "{file} is in no module, so nothing validates it"
        );
    }
}

#[test]
fn host_structs_match_wgsl_layouts() {
    let module = parse_and_validate("metrics");
    assert_eq!(struct_size(&module, "Params") as usize, std::mem::size_of::<Params>());
    assert_eq!(struct_size(&module, "Family") as usize, std::mem::size_of::<FamilyGpu>());
    assert_eq!(struct_size(&module, "Step") as usize, std::mem::size_of::<Step>());
    assert_eq!(struct_size(&module, "MetricsPartial") as usize, std::mem::size_of::<MetricsPartial>());
    assert_eq!(struct_size(&module, "ColliderRecord") as usize, std::mem::size_of::<ColliderRecord>());
}

/// The value of the module-scope `const name: u32`.
fn u32_constant(module: &naga::Module, name: &str) -> u32 {
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no const {name} in the module"));
    match module.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => v,
        ref other => panic!("{name} is not a u32 literal: {other:?}"),
    }
}

#[test]
fn shape_and_response_constants_match_wgsl() {
    let host = [
        ("SHAPE_SPHERE", SHAPE_SPHERE),
        ("SHAPE_CAPSULE", SHAPE_CAPSULE),
        ("SHAPE_PLANE", SHAPE_PLANE),
        ("SHAPE_BOX", SHAPE_BOX),
        ("RESPONSE_REFLECT", RESPONSE_REFLECT),
        ("RESPONSE_RAY_SPHERE", RESPONSE_RAY_SPHERE),
        ("RESPONSE_PROJECT", RESPONSE_PROJECT),
    ];
    for module_name in ["per_stage", "metrics"] {
        let module = parse_and_validate(module_name);
        for (name, value) in host {
            assert_eq!(u32_constant(&module, name), value, "{module_name}: {name} differs between WGSL and layout.rs");
        }
    }
    let fused = parse_and_validate("fused_small_cloth");
    for (name, value) in [
        ("INTEGRATOR_RK4", tela_gpu::INTEGRATOR_RK4),
        ("INTEGRATOR_SYMPLECTIC_EULER", tela_gpu::INTEGRATOR_SYMPLECTIC_EULER),
        ("INTEGRATOR_VERLET", tela_gpu::INTEGRATOR_VERLET),
    ] {
        assert_eq!(u32_constant(&fused, name), value, "fused_small_cloth: {name} differs between WGSL and layout.rs");
    }
    // Distinct within each enum, or a record could mean two things.
    for group in [&host[..4], &host[4..]] {
        for (i, a) in group.iter().enumerate() {
            assert!(group[i + 1..].iter().all(|b| b.1 != a.1), "{} shares its value", a.0);
        }
    }
}
