//! Every composed shader translates with naga's Metal (MSL) and Direct3D 12 (HLSL) writers,
//! the backends wgpu uses on macOS and Windows. This machine runs only the Vulkan and GL
//! ones (lavapipe, llvmpipe), which the GPU tests exercise: a construct that the other two
//! writers reject fails here instead of on a user's adapter. The platform's own compiler
//! (Metal's, DXC or FXC) still runs only there. No GPU needed.

use seepsph::gpu::shader;

fn validated(name: &str, src: &str) -> (naga::Module, naga::valid::ModuleInfo) {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}: WGSL parse error:\n{}", e.emit_to_string(src)));
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{name}: naga validation error:\n{}", e.emit_to_string(src)));
    (module, info)
}

/// Every shader of `shader::all_composed` with its entry points' names.
fn shaders() -> Vec<(&'static str, naga::Module, naga::valid::ModuleInfo)> {
    let all = shader::all_composed();
    assert!(all.iter().any(|(n, _)| *n == "momentum.wgsl"));
    all.into_iter()
        .map(|(name, src)| {
            let (m, info) = validated(name, &src);
            assert!(!m.entry_points.is_empty(), "{name} has no entry point");
            (name, m, info)
        })
        .collect()
}

#[test]
fn every_shader_translates_to_metal() {
    // MSL 2.3, what wgpu's Metal backend asks for on macOS 11 and iOS 14.
    let options = naga::back::msl::Options {
        lang_version: (2, 3),
        ..Default::default()
    };
    for (name, module, info) in shaders() {
        let (msl, _) = naga::back::msl::write_string(&module, &info, &options, &Default::default())
            .unwrap_or_else(|e| panic!("{name}: MSL translation failed: {e}"));
        for ep in &module.entry_points {
            assert!(msl.contains(&ep.name), "{name}: no {} in the MSL", ep.name);
        }
    }
}

#[test]
fn every_shader_translates_to_hlsl() {
    // Shader model 5.1 (FXC, the floor of Direct3D 12) and 6.0 (DXC).
    for model in [
        naga::back::hlsl::ShaderModel::V5_1,
        naga::back::hlsl::ShaderModel::V6_0,
    ] {
        let options = naga::back::hlsl::Options {
            shader_model: model,
            ..Default::default()
        };
        for (name, module, info) in shaders() {
            let mut hlsl = String::new();
            let pipeline = naga::back::hlsl::PipelineOptions::default();
            naga::back::hlsl::Writer::new(&mut hlsl, &options, &pipeline)
                .write(&module, &info, None)
                .unwrap_or_else(|e| panic!("{name}: HLSL ({model:?}) translation failed: {e}"));
            for ep in &module.entry_points {
                assert!(
                    hlsl.contains(&ep.name),
                    "{name}: no {} in the HLSL",
                    ep.name
                );
            }
        }
    }
}
