// Particles as discs: one instanced quad (two triangles, six vertices) per particle, a
// fragment outside the unit circle is discarded. World coordinates (m) go to clip space by
// `scale` and `offset`; `radius` is the disc radius in m. The colour comes per instance
// (RGBA8, sRGB bytes, alpha used only by the translucent overlay pipeline).

struct View {
    scale: vec2<f32>,
    offset: vec2<f32>,
    radius: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
};

@group(0) @binding(0) var<uniform> view: View;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) local: vec2<f32>,
    @location(1) color: vec4<f32>,
};

@vertex
fn vs_main(
    @builtin(vertex_index) vi: u32,
    @location(0) pos: vec2<f32>,
    @location(1) color: vec4<f32>,
) -> VsOut {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0),
        vec2<f32>(1.0, -1.0),
        vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0),
        vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, 1.0),
    );
    let c = corners[vi];
    let world = pos + c * view.radius;
    var out: VsOut;
    out.clip = vec4<f32>(world * view.scale + view.offset, 0.0, 1.0);
    out.local = c;
    out.color = color;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    if (dot(in.local, in.local) > 1.0) {
        discard;
    }
    return in.color;
}
