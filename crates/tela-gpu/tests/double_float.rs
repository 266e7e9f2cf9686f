//! The double-float arithmetic of collide.wgsl (docs/physics.md §3.1) on the
//! device itself: two-sum and two-product are exact (a driver that folded an
//! error term, or lowered `fma` to a multiply and an add, would make them
//! lose it silently), and the composite operations keep ~46 bits.

mod common;

use common::context;
use tela_gpu::{shader_source, Params};
use wgpu::util::DeviceExt;

/// Per input (a, b): two_sum1, two_prod1, df1_div(a, b), df1_sqrt(|a|) and
/// df3_dot((a, b, a) (1 + frac), (b, a, b)) as (hi, lo) pairs (the low
/// parts `frac` of their high parts, below half an ulp).
const ENTRY: &str = r#"
@group(0) @binding(8) var<storage, read_write> io: array<vec4<f32>>;

@compute @workgroup_size(16, 16, 1)
fn check(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    let i = 256u * group.x + local;
    if i >= arrayLength(&io) / 4u {
        return;
    }
    let a = io[4u * i].x;
    let b = io[4u * i].y;
    let frac = io[4u * i].z;
    let s = two_sum1(a, b);
    let p = two_prod1(a, b);
    let q = df1_div(Df1(a, 0.0), Df1(b, 0.0));
    let r = df1_sqrt(Df1(abs(a), 0.0));
    let d = df3_dot(Df3(vec3<f32>(a, b, a), vec3<f32>(a, b, a) * frac), Df3(vec3<f32>(b, a, b), vec3<f32>(0.0)));
    io[4u * i + 1u] = vec4<f32>(s.hi, s.lo, p.hi, p.lo);
    io[4u * i + 2u] = vec4<f32>(q.hi, q.lo, r.hi, r.lo);
    io[4u * i + 3u] = vec4<f32>(d.hi, d.lo, 0.0, 0.0);
}
"#;

/// A deterministic spread of f32 values over many binades, both signs.
fn inputs(n: usize) -> Vec<(f32, f32, f32)> {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    (0..n)
        .map(|_| {
            let mut val = |scale: i32| {
                let r = next();
                let m = 1.0 + (r >> 40) as f64 / (1u64 << 24) as f64;
                let e = (r % 16) as i32 - 8 + scale;
                let sign = if r & (1 << 20) == 0 { 1.0 } else { -1.0 };
                (sign * m * 2f64.powi(e)) as f32
            };
            let a = val(0);
            let b = val(0);
            (a, b, 0.75 * 2f32.powi(-26))
        })
        .collect()
}

fn run(points: &[(f32, f32, f32)]) -> Vec<[f32; 4]> {
    let ctx = context();
    let source = format!("{}{ENTRY}", shader_source("metrics").expect("the metrics module"));
    let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("double_float check"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let pipeline = ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("double_float check"),
        layout: None,
        module: &module,
        entry_point: Some("check"),
        compilation_options: Default::default(),
        cache: None,
    });
    let params = Params { one: 1.0, ..Default::default() };
    let params = ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::bytes_of(&params),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let mut data = vec![[0f32; 4]; 4 * points.len()];
    for (k, &(a, b, frac)) in points.iter().enumerate() {
        data[4 * k] = [a, b, frac, 0.0];
    }
    let bytes = (data.len() * 16) as u64;
    let io = ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&data),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
    });
    let back = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 8, resource: io.as_entire_binding() },
        ],
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups((points.len() as u32).div_ceil(256), 1, 1);
    }
    enc.copy_buffer_to_buffer(&io, 0, &back, 0, bytes);
    ctx.queue.submit([enc.finish()]);
    let slice = back.slice(..);
    slice.map_async(wgpu::MapMode::Read, |r| r.expect("map"));
    ctx.device.poll(wgpu::PollType::wait_indefinitely()).expect("poll");
    let view = slice.get_mapped_range().expect("mapped range");
    bytemuck::cast_slice::<u8, [f32; 4]>(&view).to_vec()
}

#[test]
fn two_sum_and_two_product_are_exact_and_composites_keep_46_bits() {
    let points = inputs(4096);
    let out = run(&points);
    let rel = |got: f64, want: f64| ((got - want) / want).abs();
    let (mut worst_div, mut worst_sqrt, mut worst_dot) = (0f64, 0f64, 0f64);
    for (k, &(a, b, frac)) in points.iter().enumerate() {
        let [s_hi, s_lo, p_hi, p_lo] = out[4 * k + 1];
        let [q_hi, q_lo, r_hi, r_lo] = out[4 * k + 2];
        let [d_hi, d_lo, _, _] = out[4 * k + 3];
        let (a64, b64) = (a as f64, b as f64);
        // f32 + f32 and f32 * f32 are exact in f64.
        assert_eq!(s_hi as f64 + s_lo as f64, a64 + b64, "two_sum1({a:e}, {b:e})");
        assert_eq!(p_hi as f64 + p_lo as f64, a64 * b64, "two_prod1({a:e}, {b:e}): the error term is lost");
        worst_div = worst_div.max(rel(q_hi as f64 + q_lo as f64, a64 / b64));
        worst_sqrt = worst_sqrt.max(rel(r_hi as f64 + r_lo as f64, a64.abs().sqrt()));
        let (lo_a, lo_b) = ((a * frac) as f64, (b * frac) as f64);
        let dot = (a64 + lo_a) * b64 * 2.0 + (b64 + lo_b) * a64;
        // Relative to the terms' size: a sum may cancel.
        let size = 3.0 * (a64 * b64).abs();
        worst_dot = worst_dot.max(((d_hi as f64 + d_lo as f64) - dot).abs() / size);
    }
    println!("relative errors: div {worst_div:.2e}, sqrt {worst_sqrt:.2e}, dot {worst_dot:.2e}");
    let bound = 2f64.powi(-46);
    assert!(worst_div < bound, "df1_div: {worst_div:.2e} relative (bound {bound:.2e})");
    assert!(worst_sqrt < bound, "df1_sqrt: {worst_sqrt:.2e} relative (bound {bound:.2e})");
    assert!(worst_dot < bound, "df3_dot: {worst_dot:.2e} relative (bound {bound:.2e})");
}
