//! The headless wgpu renderer (GL through EGL, or Vulkan; `WGPU_BACKEND`
//! selects). Device, pipelines and buffers are created once; each frame
//! cuts the proxies into pieces (pieces.rs), lists every pixel they shade
//! (atlas.rs), writes two small uniform buffers and the list, shades the
//! list into an R8 atlas, copies it to a mapped buffer, and writes its
//! texels over the caller's buffer filled with the background.

use kinematics::{Intrinsics, RowSpans};

use bytemuck::Zeroable;

use std::time::{Duration, Instant};

use crate::atlas::{Atlas, ATLAS_WIDTH};
use crate::error::RenderError;
use crate::pieces::{Piece, ProxyRect};
use crate::rule::{exact_limb, Coverage, PixelRule};
use crate::scene::{Scene, MAX_CYLINDERS};

const SHADER: &str = include_str!("../../shaders/cylinders.wgsl");

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    k_inv: [[f32; 4]; 3],
    shade: [f32; 4],
    light: [f32; 4],
    atlas: [u32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuCylinder {
    p0_radius: [f32; 4],
    axis_len: [f32; 4],
    g_albedo: [f32; 4],
    consts: [f32; 4],
    /// p0·L, a·L, 1/r, r² (L: the light direction)
    lit: [f32; 4],
    /// p0·a + len, |p1|²
    ends: [f32; 4],
    /// The two limb lines (pixel lines, unit normals, the cylinder on the
    /// negative side) for the exact-coverage pixels; zeros without them.
    limb0: [f32; 4],
    limb1: [f32; 4],
}

/// One draw call's uniform (shader `Draw`): a group's candidate set, its
/// first candidate, its second and its third (the sample count is a
/// pipeline constant).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuDraw {
    mask: u32,
    own: u32,
    second: u32,
    third: u32,
    pad: [u32; 60],
}

/// Bytes between draw uniforms (dynamic offsets need 256-byte alignment).
const DRAW_STRIDE: u64 = 256;
const _: () = assert!(std::mem::size_of::<GpuDraw>() as u64 == DRAW_STRIDE);
/// Draw uniforms the buffer holds at first; it grows when a frame needs more.
const INITIAL_DRAWS: usize = 64;

/// Rows of an atlas band: llvmpipe shades a primitive's fragments in 4×4
/// blocks, so each group starts on a band and fills it column by column
/// ([`band_texel`]): its rectangles cover whole blocks but for its last
/// column (a row-by-row fill leaves a 1-row strip at each end of a group,
/// whose blocks run a quarter full).
const BAND_ROWS: u32 = 4;
/// A lookup texel that holds no pixel (the padding after a group's last band).
const NO_PIXEL: u32 = u32::MAX;

/// The atlas texel `(x, y)` of entry `i` of a group whose bands start at
/// row `base`, in an atlas `width` texels wide: band after band, each
/// column by column, top to bottom ([`place_group`] fills them so).
#[cfg(test)]
fn band_texel(i: u32, base: u32, width: u32) -> (u32, u32) {
    let band = BAND_ROWS * width;
    let j = i % band;
    (j / BAND_ROWS, base + BAND_ROWS * (i / band) + j % BAND_ROWS)
}

/// Writes a group's entries into the lookup texels (`lookup`: rows of
/// `width` texels, grown to hold the group's bands, the padding
/// [`NO_PIXEL`]) where [`band_texel`] puts them, for a group whose bands
/// start at row `base`; returns the row after its last band.
fn place_group(entries: &[u32], base: u32, width: u32, lookup: &mut Vec<u32>) -> u32 {
    let bands = (entries.len() as u32).div_ceil(BAND_ROWS * width);
    let end = base + BAND_ROWS * bands;
    lookup.resize((end * width) as usize, NO_PIXEL);
    // band by band, column by column: no division per entry
    let (w, rows) = (width as usize, BAND_ROWS as usize);
    for (k, band) in entries.chunks(rows * w).enumerate() {
        let top = (base as usize + rows * k) * w;
        for (x, column) in band.chunks(rows).enumerate() {
            for (r, &p) in column.iter().enumerate() {
                lookup[top + r * w + x] = p;
            }
        }
    }
    end
}

/// The rectangles `(x0, x1, y0, y1)` (texels `x0..x1`, rows `y0..y1`; some
/// may be empty) that cover exactly the texels of a group of `n` entries
/// whose bands start at row `base` ([`band_texel`]): its full bands, the
/// full columns of its last band, and that band's last, partial column.
fn band_rects(n: u32, base: u32, width: u32) -> [(u32, u32, u32, u32); 3] {
    let (full, rem) = (n / (BAND_ROWS * width), n % (BAND_ROWS * width));
    let (cols, last) = (rem / BAND_ROWS, rem % BAND_ROWS);
    let tail = base + BAND_ROWS * full;
    [(0, width, base, tail), (0, cols, tail, tail + BAND_ROWS), (cols, cols + 1, tail, tail + last)]
}

/// A corner of a rectangle of atlas texels (texel centres at integers).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
struct AtlasVertex {
    texel: [f32; 2],
}

/// Vertices the rectangle buffer holds at first (six per rectangle, about
/// three rectangles per group); it grows when a frame needs more.
const INITIAL_VERTICES: usize = 64 * MAX_CYLINDERS;

fn draw_buffer(device: &wgpu::Device, layout: &wgpu::BindGroupLayout, draws: usize) -> (wgpu::Buffer, wgpu::BindGroup) {
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("draws"),
        size: DRAW_STRIDE * draws as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("draw"),
        layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: &buffer,
                offset: 0,
                size: wgpu::BufferSize::new(DRAW_STRIDE),
            }),
        }],
    });
    (buffer, group)
}

fn vertex_buffer(device: &wgpu::Device, vertices: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("atlas rectangles"),
        size: (vertices * std::mem::size_of::<AtlasVertex>()) as u64,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// Mesa prints "XDG_RUNTIME_DIR is invalid or not set" at every device
/// creation when the variable is unset: this points it at a private 0700
/// directory (one shared by all runs, so nothing piles up in /tmp).
///
/// It changes the process environment, so call it at the start of `main`,
/// before any thread exists (another thread reading the environment
/// meanwhile would race it); the renderer itself never touches the
/// environment. Does nothing where the variable is set.
pub fn set_mesa_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return;
    }
    let dir = std::env::temp_dir().join("legservo-xdg-runtime");
    if std::fs::create_dir_all(&dir).is_ok() {
        use std::os::unix::fs::PermissionsExt;
        if std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).is_ok() {
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
    }
}

/// Which adapter the renderer runs on.
#[derive(Debug, Clone)]
pub struct AdapterDescription {
    pub name: String,
    pub backend: String,
    pub driver: String,
}

/// A headless renderer for one image size.
pub struct GpuRenderer {
    last_timing: FrameTiming,
    device: wgpu::Device,
    queue: wgpu::Queue,
    bind_group: wgpu::BindGroup,
    /// Per draw call: its [`GpuDraw`] (dynamic offset into `draws`).
    draw_layout: wgpu::BindGroupLayout,
    draws: wgpu::Buffer,
    draw_group: wgpu::BindGroup,
    draw_capacity: usize,
    /// This frame's draws' uniforms, one per group of the list.
    draw_uniforms: Vec<GpuDraw>,
    params: wgpu::Buffer,
    cylinders: wgpu::Buffer,
    vertices: wgpu::Buffer,
    intrinsics: Intrinsics,
    adapter: AdapterDescription,
    /// The atlas rectangles' vertices, and the GPU buffer's capacity in vertices.
    quad_vertices: Vec<AtlasVertex>,
    vertex_capacity: usize,
    samples_per_axis: u32,
    /// How mixed pixels are integrated.
    coverage: Coverage,
    scene_layout: wgpu::BindGroupLayout,
    /// Groups shaded once: one candidate (`fs_list_centre_one`), more
    /// (`fs_list_centre`); with all samples: one candidate (`fs_list_one`),
    /// two (`fs_list_two`), four or more (`fs_list`); exact coverage
    /// (`fs_list_exact`); all samples of three candidates (`fs_list_three`).
    atlas_pipelines: [wgpu::RenderPipeline; 7],
    /// This frame's pieces (pieces.rs) and their pixel list (atlas.rs).
    pieces: Vec<Piece>,
    atlas: Atlas,
    /// Texels per atlas row: [`ATLAS_WIDTH`], or more where the device's
    /// largest texture could not hold every pixel of a frame (with the
    /// padding of 64 groups' last bands; a frame that needs more is an
    /// error, not a panic).
    atlas_width: u32,
    /// Atlas draw calls: (first vertex, end vertex, draw uniform index,
    /// entry of `atlas_pipelines`).
    atlas_runs: Vec<(u32, u32, u32, usize)>,
    lookup_data: Vec<u32>,
    atlas_target: AtlasTarget,
}

/// The off-screen atlas (atlas.rs): its R8 target, the lookup texture of
/// frame pixels, and the readback buffer, for `rows` rows of [`ATLAS_WIDTH`].
struct AtlasTarget {
    rows: u32,
    target_texture: wgpu::Texture,
    target: wgpu::TextureView,
    lookup: wgpu::Texture,
    readback: wgpu::Buffer,
}

/// A plain 2-D texture of `width × height` texels.
fn texture_2d(
    device: &wgpu::Device,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
    label: &str,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

impl AtlasTarget {
    fn new(device: &wgpu::Device, width: u32, rows: u32) -> Self {
        let texture = |format, usage, label| texture_2d(device, (width, rows), format, usage, label);
        let target_texture = texture(
            wgpu::TextureFormat::R8Unorm,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            "atlas",
        );
        let lookup = texture(
            wgpu::TextureFormat::R32Uint,
            wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            "atlas lookup",
        );
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("atlas readback"),
            size: u64::from(width) * u64::from(rows),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self { rows, target: target_texture.create_view(&Default::default()), target_texture, lookup, readback }
    }
}

fn scene_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    params: &wgpu::Buffer,
    cylinders: &wgpu::Buffer,
    lookup: &wgpu::Texture,
) -> wgpu::BindGroup {
    let view = lookup.create_view(&Default::default());
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("scene"),
        layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: cylinders.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&view) },
        ],
    })
}

impl GpuRenderer {
    /// Create the device and everything a frame needs. Backends come from
    /// `WGPU_BACKEND` (e.g. `gl`, `vulkan`), default all.
    pub fn new(intrinsics: Intrinsics, samples_per_axis: u32) -> Result<Self, RenderError> {
        Self::with_backends(intrinsics, samples_per_axis, None)
    }

    /// As [`GpuRenderer::new`], on the named backend (`"gl"`, `"vulkan"`)
    /// instead of the environment's choice.
    pub fn with_backends(
        intrinsics: Intrinsics,
        samples_per_axis: u32,
        backend: Option<&str>,
    ) -> Result<Self, RenderError> {
        if samples_per_axis == 0 || samples_per_axis > 16 {
            return Err(RenderError::Samples(samples_per_axis));
        }
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::all();
        let desc = match backend {
            None => desc.with_env(),
            Some(name) => {
                desc.backends = wgpu::Backends::from_comma_list(name);
                desc
            }
        };
        let backends = desc.backends;
        let instance = wgpu::Instance::new(desc);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        }))
        .map_err(|e| RenderError::NoAdapter { backends: format!("{backends:?}"), message: e.to_string() })?;
        let info = adapter.get_info();
        let description = AdapterDescription {
            name: info.name.clone(),
            backend: format!("{:?}", info.backend),
            driver: info.driver.clone(),
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("legservo camera"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;

        let (w, h) = (intrinsics.width_px, intrinsics.height_px);
        let max_dim = device.limits().max_texture_dimension_2d;
        if w > max_dim || h > max_dim {
            return Err(RenderError::ImageTooLarge { width: w, height: h, max: max_dim });
        }
        // a validation error in the built-in shader is a bug: report it, do not panic
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("cylinders.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("params"),
            size: std::mem::size_of::<Params>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let cylinders = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("cylinders"),
            size: (std::mem::size_of::<GpuCylinder>() * MAX_CYLINDERS) as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let vertex_capacity = INITIAL_VERTICES;
        let vertices = vertex_buffer(&device, vertex_capacity);
        let uniform_entry = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene"),
            entries: &[
                uniform_entry(0),
                uniform_entry(1),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Uint,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
            ],
        });
        // rows of a multiple of ATLAS_WIDTH (copies need 256-byte rows) such
        // that every pixel of a frame fits, each listed once (else the widest:
        // a frame that lists more is an error, see render_into)
        let pixels = u64::from(w) * u64::from(h);
        let widest = (max_dim / ATLAS_WIDTH * ATLAS_WIDTH).max(ATLAS_WIDTH);
        let atlas_width = (ATLAS_WIDTH..=widest)
            .step_by(ATLAS_WIDTH as usize)
            // room for every pixel, and for the padding of 64 groups' last bands
            .find(|&a| u64::from(a) * u64::from(max_dim.saturating_sub(64 * BAND_ROWS)) >= pixels)
            .unwrap_or(widest);
        let atlas_target = AtlasTarget::new(&device, atlas_width, 16);
        let bind_group = scene_group(&device, &layout, &params, &cylinders, &atlas_target.lookup);
        let draw_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("draw"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(DRAW_STRIDE),
                },
                count: None,
            }],
        });
        let (draws, draw_group) = draw_buffer(&device, &draw_layout, INITIAL_DRAWS);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("cylinders"),
            bind_group_layouts: &[Some(&layout), Some(&draw_layout)],
            immediate_size: 0,
        });
        let lattice = crate::scene::sample_lattice(samples_per_axis);
        let constants = [("SAMPLES", f64::from(lattice.0)), ("LATTICE_G", f64::from(lattice.1))];
        let pipeline_for = |vertex_entry: &str, fragment_entry: &str| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(fragment_entry),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vertex_entry),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<AtlasVertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &wgpu::vertex_attr_array![0 => Float32x2],
                    })],
                },
                primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
                depth_stencil: None,
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fragment_entry),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: if fragment_entry.starts_with("fs_list") { &constants } else { &[] },
                        ..Default::default()
                    },
                    targets: &[Some(wgpu::ColorTargetState {
                        format: wgpu::TextureFormat::R8Unorm,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let atlas_pipelines = [
            pipeline_for("vs_atlas", "fs_list_centre_one"),
            pipeline_for("vs_atlas", "fs_list_centre"),
            pipeline_for("vs_atlas", "fs_list_one"),
            pipeline_for("vs_atlas", "fs_list_two"),
            pipeline_for("vs_atlas", "fs_list"),
            pipeline_for("vs_atlas", "fs_list_exact"),
            pipeline_for("vs_atlas", "fs_list_three"),
        ];
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Device(format!("the built-in shader is invalid (a bug): {e}")));
        }
        Ok(Self {
            device,
            queue,
            draw_layout,
            draws,
            draw_group,
            draw_capacity: INITIAL_DRAWS,
            draw_uniforms: Vec::with_capacity(INITIAL_DRAWS),
            bind_group,
            params,
            cylinders,
            vertices,
            intrinsics,
            adapter: description,
            quad_vertices: Vec::with_capacity(vertex_capacity),
            vertex_capacity,
            samples_per_axis,
            coverage: Coverage::Supersampled,
            scene_layout: layout,
            atlas_pipelines,
            pieces: Vec::new(),
            atlas: Atlas::new(w, h),
            atlas_width,
            atlas_runs: Vec::new(),
            lookup_data: Vec::new(),
            atlas_target,
            last_timing: FrameTiming::default(),
        })
    }

    fn check_len(&self, out: &[u8]) -> Result<(), RenderError> {
        let expected = self.intrinsics.width_px as usize * self.intrinsics.height_px as usize;
        if out.len() == expected {
            Ok(())
        } else {
            Err(RenderError::BufferSize { expected, actual: out.len() })
        }
    }

    /// Integrates the mixed pixels with `coverage` from the next frame on.
    pub fn set_coverage(&mut self, coverage: Coverage) {
        self.coverage = coverage;
    }

    pub fn coverage(&self) -> Coverage {
        self.coverage
    }

    pub fn adapter(&self) -> &AdapterDescription {
        &self.adapter
    }

    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intrinsics
    }

    /// Render `scene` and read it back into `out` (`W × H` bytes, row-major).
    pub fn render_into(&mut self, scene: &Scene, out: &mut [u8]) -> Result<(), RenderError> {
        let t0 = Instant::now();
        self.check_len(out)?;
        out.fill(scene.shading.background_grey());
        self.render_from(scene, out, t0, None)
    }

    /// [`GpuRenderer::render_into`] for a buffer that holds the scene's
    /// background grey ([`Shading::background_grey`]) at every pixel
    /// already: only the pixels a cylinder may cover are written. For a
    /// caller that must initialise its buffer anyway (the camera process
    /// fills its shared-memory loan with the background instead of zeros),
    /// it saves a pass over the frame.
    ///
    /// [`Shading::background_grey`]: crate::scene::Shading::background_grey
    pub fn render_over_background(&mut self, scene: &Scene, out: &mut [u8]) -> Result<(), RenderError> {
        self.render_from(scene, out, Instant::now(), None)
    }

    /// Renders only the pixels `windows` holds: they are filled with the
    /// background, then the scene's pixels among them are listed, shaded
    /// and written, each with the value it has in the whole frame. Every
    /// other pixel of `out` is left as it was.
    pub fn render_windows(&mut self, scene: &Scene, out: &mut [u8], windows: &RowSpans) -> Result<(), RenderError> {
        let t0 = Instant::now();
        self.check_len(out)?;
        fill_windows(out, windows, scene.shading.background_grey());
        self.render_from(scene, out, t0, Some(windows))
    }

    /// Where the last frame's time went ([`FrameTiming`]).
    pub fn last_timing(&self) -> FrameTiming {
        self.last_timing
    }

    /// [`GpuRenderer::render_over_background`] of a frame begun at `t0`.
    fn render_from(
        &mut self,
        scene: &Scene,
        out: &mut [u8],
        t0: Instant,
        windows: Option<&RowSpans>,
    ) -> Result<(), RenderError> {
        self.check_len(out)?;
        let k = self.intrinsics;
        let w = k.width_px;
        let k_inv = k.k_inv();
        let s = &scene.shading;
        // the per-cylinder data of the pixel rule (rule.rs), which the rims'
        // classification needs too; slot i = the scene's cylinder i, a
        // degenerate cylinder keeps an empty slot
        let rule = PixelRule::with_coverage(scene, &k, self.samples_per_axis, self.coverage);
        let count = rule.count;
        let mut gpu_cyl = [GpuCylinder::zeroed(); MAX_CYLINDERS];
        let mut rects = [None; MAX_CYLINDERS];
        for (i, (c, p)) in scene.cylinders().iter().zip(rule.prepared).enumerate().take(count) {
            let Some(p) = p else { continue };
            let v3 = |v: &nalgebra::Vector3<f64>, w: f64| [v.x as f32, v.y as f32, v.z as f32, w as f32];
            gpu_cyl[i] = GpuCylinder {
                p0_radius: v3(&p.p0, p.radius_m),
                axis_len: v3(&p.a, p.len),
                g_albedo: v3(&p.g, p.albedo),
                consts: [p.pa as f32, p.p0sq as f32, p.qc as f32, 0.0],
                lit: [
                    p.p0.dot(&s.light_dir_c) as f32,
                    p.a.dot(&s.light_dir_c) as f32,
                    (1.0 / p.radius_m) as f32,
                    (p.radius_m * p.radius_m) as f32,
                ],
                ends: [(p.pa + p.len) as f32, (p.p0sq + 2.0 * p.len * p.pa + p.len * p.len) as f32, 0.0, 0.0],
                limb0: rule.interiors[i].map_or([0.0; 4], |int| v3(&int.lines[0], 0.0)),
                limb1: rule.interiors[i].map_or([0.0; 4], |int| v3(&int.lines[1], 0.0)),
            };
            rects[i] = ProxyRect::of(c, &k);
        }
        // in windows, the pieces of the cylinders whose quads (grown by a
        // pixel, for the clipped pieces' rounding) hold a window pixel
        let wanted = match windows {
            Some(w) if !w.is_full() => (0..count)
                .filter(|&i| rects[i].is_some_and(|r| crate::scan::meets_windows(&r.corners(1.0), w)))
                .fold(0, |m, i| m | 1 << i),
            _ => u32::MAX,
        };
        crate::pieces::build_some(&rects[..count], &rule.interiors[..count], wanted, &mut self.pieces);
        self.atlas.build(&self.pieces, &rule, &k_inv, windows);
        // each group in its own bands of the atlas (see `band_texel`), covered by at most three rectangles
        let aw = self.atlas_width;
        self.quad_vertices.clear();
        self.draw_uniforms.clear();
        self.atlas_runs.clear();
        let mut rows = 0u32;
        self.lookup_data.clear();
        // a group with no pixel (a core outside the windows) takes no draw
        for g in self.atlas.groups.iter().filter(|g| g.end > g.start) {
            let first = self.quad_vertices.len() as u32;
            let n = g.end - g.start;
            for (x0, x1, y0, y1) in band_rects(n, rows, aw) {
                if x1 > x0 && y1 > y0 {
                    let (x0, x1) = (x0 as f32 - 0.5, x1 as f32 - 0.5);
                    let (y0, y1) = (y0 as f32 - 0.5, y1 as f32 - 0.5);
                    let v = |x: f32, y: f32| AtlasVertex { texel: [x, y] };
                    self.quad_vertices.extend_from_slice(&[
                        v(x0, y0),
                        v(x1, y0),
                        v(x1, y1),
                        v(x0, y0),
                        v(x1, y1),
                        v(x0, y1),
                    ]);
                }
            }
            rows = place_group(&self.atlas.pixels[g.start as usize..g.end as usize], rows, aw, &mut self.lookup_data);
            let one = g.mask.count_ones() == 1;
            let limb = exact_limb(g.samples);
            let pipeline = match limb {
                Some(_) => 5,
                None if g.samples <= 1 => usize::from(!one),
                None if g.mask.count_ones() == 3 => 6,
                None => 1 + (g.mask.count_ones() as usize).min(3),
            };
            // the candidates after the first
            let rest = g.mask & (g.mask - 1);
            self.atlas_runs.push((first, self.quad_vertices.len() as u32, self.draw_uniforms.len() as u32, pipeline));
            self.draw_uniforms.push(GpuDraw {
                mask: g.mask,
                own: g.mask.trailing_zeros(),
                // the second candidate, or the limb line of an exact group
                second: limb.map_or(rest.trailing_zeros().min(31), |k| k as u32),
                third: (rest & rest.wrapping_sub(1)).trailing_zeros().min(31),
                pad: [0; 60],
            });
        }
        let listed = self.atlas.pixels.len() as u64;
        let samples =
            self.atlas.groups.iter().map(|g| u64::from(g.end - g.start) * shading_evaluations(g.samples)).sum();
        if rows == 0 {
            self.last_timing =
                FrameTiming { prepare: t0.elapsed(), shade: Duration::ZERO, submitted: None, listed, samples };
            return Ok(()); // nothing in view
        }
        if rows > self.atlas_target.rows {
            let max = self.device.limits().max_texture_dimension_2d;
            if rows > max {
                return Err(RenderError::Device(format!(
                    "{} pixels need an atlas of {aw} × {rows} texels, over the adapter's {max}",
                    self.atlas.pixels.len()
                )));
            }
            self.atlas_target = AtlasTarget::new(&self.device, aw, rows.next_power_of_two().min(max));
            self.bind_group =
                scene_group(&self.device, &self.scene_layout, &self.params, &self.cylinders, &self.atlas_target.lookup);
        }
        self.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &self.atlas_target.lookup,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            bytemuck::cast_slice(&self.lookup_data),
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * aw), rows_per_image: Some(rows) },
            wgpu::Extent3d { width: aw, height: rows, depth_or_array_layers: 1 },
        );
        if self.draw_uniforms.len() > self.draw_capacity {
            self.draw_capacity = self.draw_uniforms.len().next_power_of_two();
            (self.draws, self.draw_group) = draw_buffer(&self.device, &self.draw_layout, self.draw_capacity);
        }
        self.queue.write_buffer(&self.draws, 0, bytemuck::cast_slice(&self.draw_uniforms));
        if self.quad_vertices.len() > self.vertex_capacity {
            // a busier scene than any before: grow once (never per frame in a steady scene)
            self.vertex_capacity = self.quad_vertices.len().next_power_of_two();
            self.vertices = vertex_buffer(&self.device, self.vertex_capacity);
        }
        let row = |r: usize| [k_inv[(r, 0)] as f32, k_inv[(r, 1)] as f32, k_inv[(r, 2)] as f32, 0.0];
        let params = Params {
            k_inv: [row(0), row(1), row(2)],
            shade: [s.background as f32, s.ambient as f32, s.diffuse as f32, 0.0],
            light: [s.light_dir_c.x as f32, s.light_dir_c.y as f32, s.light_dir_c.z as f32, 0.0],
            atlas: [aw, self.atlas_target.rows, 0, 0],
        };
        self.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        self.queue.write_buffer(&self.cylinders, 0, bytemuck::cast_slice(&gpu_cyl));
        self.queue.write_buffer(&self.vertices, 0, bytemuck::cast_slice(&self.quad_vertices));
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("pixel list"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.atlas_target.target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.bind_group, &[]);
            let bytes = (self.quad_vertices.len() * std::mem::size_of::<AtlasVertex>()) as u64;
            pass.set_vertex_buffer(0, self.vertices.slice(..bytes));
            for &(start, end, d, pipeline) in &self.atlas_runs {
                pass.set_pipeline(&self.atlas_pipelines[pipeline]);
                pass.set_bind_group(1, &self.draw_group, &[d * DRAW_STRIDE as u32]);
                pass.draw(start..end, 0..1);
            }
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.atlas_target.target_texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.atlas_target.readback,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(aw), rows_per_image: Some(rows) },
            },
            wgpu::Extent3d { width: aw, height: rows, depth_or_array_layers: 1 },
        );
        let submitted = Instant::now();
        let prepared = submitted - t0;
        let submission = self.queue.submit(Some(encoder.finish()));
        let (tx, rx) = std::sync::mpsc::channel();
        let atlas_bytes = u64::from(aw) * u64::from(rows);
        self.atlas_target.readback.map_async(wgpu::MapMode::Read, ..atlas_bytes, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::Wait { submission_index: Some(submission), timeout: None })
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| RenderError::Readback(e.to_string()))?
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        {
            let mapped = self
                .atlas_target
                .readback
                .get_mapped_range(..atlas_bytes)
                .map_err(|e| RenderError::Readback(e.to_string()))?;
            let wu = w as usize;
            for (&p, &v) in self.lookup_data.iter().zip(mapped.iter()) {
                if p != NO_PIXEL {
                    out[(p >> 16) as usize * wu + (p & 0xffff) as usize] = v;
                }
            }
        }
        self.atlas_target.readback.unmap();
        self.last_timing =
            FrameTiming { prepare: prepared, shade: submitted.elapsed(), submitted: Some(submitted), listed, samples };
        Ok(())
    }
}

/// Where a frame's time went, on the thread that asked for it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FrameTiming {
    /// The CPU's part: the pixel rule, the pieces, the pixel list (on two
    /// threads), the uploads, up to the submission.
    pub prepare: Duration,
    /// From the submission to the frame written: llvmpipe's (or the
    /// device's) shading of the list, the read-back and the scatter.
    pub shade: Duration,
    /// When the work was submitted (`None` when nothing was in view).
    pub submitted: Option<Instant>,
    /// Pixels listed and shaded, and the samples they took.
    pub listed: u64,
    pub samples: u64,
}

/// The intersections a pixel of sample count `samples` takes: its
/// supersamples, or at most three stretches of the exact coverage's nodes.
pub fn shading_evaluations(samples: u32) -> u64 {
    match exact_limb(samples) {
        Some(_) => 3 * crate::coverage::POINTS as u64,
        None => u64::from(samples.max(1)),
    }
}

/// Fills the pixels `windows` holds with `grey`.
pub fn fill_windows(out: &mut [u8], windows: &RowSpans, grey: u8) {
    let (w, h) = windows.size();
    if windows.is_full() {
        out.fill(grey);
        return;
    }
    for y in 0..h {
        let base = y as usize * w as usize;
        windows.each_in(y, 0, w - 1, |a, b| out[base + a as usize..=base + b as usize].fill(grey));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    /// A group's entries land on distinct texels of its own bands, and its
    /// rectangles cover those texels and no other, for group sizes around
    /// every boundary (a column, a band) and several atlas widths.
    #[test]
    fn band_rectangles_cover_exactly_the_groups_texels() {
        for width in [4, 8, 256] {
            let band = BAND_ROWS * width;
            for n in [0, 1, 3, 4, 5, band - 1, band, band + 1, 3 * band + 7, 5 * band] {
                let base = 8;
                let texels: BTreeSet<(u32, u32)> = (0..n).map(|i| band_texel(i, base, width)).collect();
                assert_eq!(texels.len(), n as usize, "width {width}, n {n}: distinct texels");
                let rows = BAND_ROWS * n.div_ceil(band);
                assert!(texels.iter().all(|&(x, y)| x < width && (base..base + rows).contains(&y)));
                let mut covered = BTreeSet::new();
                for (x0, x1, y0, y1) in band_rects(n, base, width) {
                    for y in y0..y1 {
                        for x in x0..x1 {
                            assert!(covered.insert((x, y)), "width {width}, n {n}: ({x}, {y}) covered twice");
                        }
                    }
                }
                assert_eq!(covered, texels, "width {width}, n {n}");
                // place_group puts entry i at band_texel(i) and pads the rest
                let entries: Vec<u32> = (0..n).map(|i| 1000 + i).collect();
                let mut lookup = vec![NO_PIXEL; (base * width) as usize];
                assert_eq!(place_group(&entries, base, width, &mut lookup), base + rows);
                assert_eq!(lookup.len(), ((base + rows) * width) as usize);
                for (i, &e) in (0..).zip(&entries) {
                    let (x, y) = band_texel(i, base, width);
                    assert_eq!(lookup[(y * width + x) as usize], e, "width {width}, n {n}, entry {i}");
                }
                assert_eq!(lookup.iter().filter(|&&p| p != NO_PIXEL).count(), n as usize);
            }
        }
    }
}
