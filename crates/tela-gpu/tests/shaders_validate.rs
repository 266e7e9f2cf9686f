//! Every WGSL file is parsed and validated by naga on the CPU alone (no
//! device), as composed into the modules the solver compiles; and the host
//! mirrors of the uniform and storage structs have naga's sizes.

use tela_gpu::layout::{FamilyGpu, MetricsPartial, Params, Step};
use tela_gpu::shaders::{module_source, FILES, MODULES};

fn parse_and_validate(name: &str) -> naga::Module {
    let source = module_source(name).unwrap_or_else(|| panic!("module {name} lists a file that FILES does not have"));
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
    for (name, _) in MODULES {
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
    let mut listed: Vec<String> = FILES.iter().map(|(n, _)| n.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed, "shaders::FILES must list every .wgsl file in src/shaders");
    for (file, _) in FILES {
        assert!(
            MODULES.iter().any(|(_, files)| files.contains(file)),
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
}
