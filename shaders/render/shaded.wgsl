// Shaded triangle meshes for the headless pictures (`src/render/`): Lambert lighting from one
// directional light plus a little ambient, in linear colour (the target is sRGB, so the
// hardware encodes on write and blends in linear space).
//
// Vertex buffers are the engine's output layout: `vec4<f32>` positions (w = 1) and normals
// (w = 0), stride 16, one per welded vertex; a renderer on the same device draws them as they
// are. A heat picture (`flags.y`) reads a value in [0, 1] from each position's w instead. One `DrawUniform` per draw call (a dynamic offset into one buffer) carries the camera,
// the light and the colour.

// Rust twin: `render::pipeline::DrawUniform`.
struct DrawUniform {
    view_proj: mat4x4<f32>,
    // xyz: the eye in world space.
    eye: vec4<f32>,
    // xyz: unit vector toward the light (world space); w: ambient fraction in [0, 1].
    light: vec4<f32>,
    // rgb: linear base colour; a: opacity.
    color: vec4<f32>,
    // x: 1 = light both faces (flip normals that face away from the eye), 0 = as given.
    // y: 1 = colour each vertex by its position's w in [0, 1] (`heat`), not by `color.rgb`.
    flags: vec4<f32>,
}

@group(0) @binding(0) var<uniform> draw: DrawUniform;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) heat: f32,
}

// The heat ramp's colours, linear (render::palette::HEAT_COLD, HEAT_WARM, HEAT_HOT; compared
// by tests/render/shader.rs).
const HEAT_COLD: vec3<f32> = vec3<f32>(0.05, 0.15, 0.60);
const HEAT_WARM: vec3<f32> = vec3<f32>(0.90, 0.75, 0.10);
const HEAT_HOT: vec3<f32> = vec3<f32>(0.80, 0.03, 0.02);

// Rust twin: `render::heat_color`. Blue (0), yellow (0.5), red (1), linear between, in
// linear colour.
fn heat_color(h: f32) -> vec3<f32> {
    let t = clamp(h, 0.0, 1.0);
    if (t < 0.5) {
        return mix(HEAT_COLD, HEAT_WARM, 2.0 * t);
    }
    return mix(HEAT_WARM, HEAT_HOT, 2.0 * t - 1.0);
}

@vertex
fn vs_main(@location(0) position: vec4<f32>, @location(1) normal: vec4<f32>) -> VertexOut {
    var out: VertexOut;
    out.clip = draw.view_proj * vec4<f32>(position.xyz, 1.0);
    out.world = position.xyz;
    out.normal = normal.xyz;
    out.heat = position.w;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    // The facet's own normal, from screen-space derivatives: the fallback where a vertex normal
    // is zero (degenerate neighbourhood). Computed in uniform control flow, as derivatives must be.
    let facet = cross(dpdx(in.world), dpdy(in.world));
    var n = in.normal;
    let to_eye = draw.eye.xyz - in.world;
    if (dot(n, n) < 1e-20) {
        n = facet;
    }
    if (dot(n, n) < 1e-30) {
        n = to_eye;
    }
    n = normalize(n);
    if (draw.flags.x > 0.5 && dot(n, to_eye) < 0.0) {
        n = -n;
    }
    let ambient = draw.light.w;
    let lambert = max(dot(n, draw.light.xyz), 0.0);
    let shade = ambient + (1.0 - ambient) * lambert;
    var base = draw.color.rgb;
    if (draw.flags.y > 0.5) {
        base = heat_color(in.heat);
    }
    return vec4<f32>(base * shade, draw.color.a);
}
