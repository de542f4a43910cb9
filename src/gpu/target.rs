//! The offscreen framebuffer every GPU program draws into, and its read-back: RGBA8
//! colour, a 32-bit unsigned id attachment and 32-bit float depth, with the fixed-function
//! state the oracle models (`GL_LESS` with depth writes, no blending, no face culling, no
//! scissor). One target holds a whole scene, so layers drawn one after the other compose
//! through the depth buffer exactly as the CPU path's draws into one framebuffer do.

use glow::HasContext;

use super::context::{GlContext, GpuError};
use super::objects::Objects;
use crate::pipeline::{DepthFunc, State};

/// A read-back picture: row 0 is the bottom row, as GL stores it.
#[derive(Clone, Debug, PartialEq)]
pub struct GpuImage {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// RGBA8 per pixel, row-major from the bottom.
    pub color: Vec<[u8; 4]>,
    /// Window depth in [0, 1] per pixel (1 where nothing was drawn).
    pub depth: Vec<f32>,
    /// The id each program wrote at each pixel (a glyph's instance index + 1, a surface
    /// patch's `SURFACE_IDS + patch`), 0 where nothing was drawn.
    pub ids: Vec<u32>,
}

/// An offscreen framebuffer on one context, deleted on drop.
pub struct Target<'a> {
    ctx: &'a GlContext,
    _objects: Objects<'a>,
    fbo: glow::Framebuffer,
    width: u32,
    height: u32,
}

impl<'a> Target<'a> {
    /// A `width x height` target cleared to `background`, depth 1 and id 0, bound with
    /// the draw state of the module docs.
    ///
    /// # Errors
    /// A GL failure, or a framebuffer the GL calls incomplete.
    pub fn new(
        ctx: &'a GlContext,
        width: u32,
        height: u32,
        background: [u8; 4],
    ) -> Result<Target<'a>, GpuError> {
        ctx.make_current()?;
        let gl = ctx.gl();
        let mut objects = Objects::new(gl);
        let fbo = objects.framebuffer()?;
        // SAFETY: the context is current; the objects are held by `objects`, which
        // deletes them on every path out.
        unsafe {
            gl.bind_framebuffer(glow::FRAMEBUFFER, Some(fbo));
            for (format, attachment) in [
                (glow::RGBA8, glow::COLOR_ATTACHMENT0),
                (glow::R32UI, glow::COLOR_ATTACHMENT1),
                (glow::DEPTH_COMPONENT32F, glow::DEPTH_ATTACHMENT),
            ] {
                let rb = objects.renderbuffer()?;
                gl.bind_renderbuffer(glow::RENDERBUFFER, Some(rb));
                gl.renderbuffer_storage(glow::RENDERBUFFER, format, width as i32, height as i32);
                gl.framebuffer_renderbuffer(
                    glow::FRAMEBUFFER,
                    attachment,
                    glow::RENDERBUFFER,
                    Some(rb),
                );
            }
            gl.draw_buffers(&[glow::COLOR_ATTACHMENT0, glow::COLOR_ATTACHMENT1]);
            let status = gl.check_framebuffer_status(glow::FRAMEBUFFER);
            if status != glow::FRAMEBUFFER_COMPLETE {
                return Err(GpuError::Framebuffer(status));
            }
        }
        let target = Target {
            ctx,
            _objects: objects,
            fbo,
            width,
            height,
        };
        target.bind()?;
        // SAFETY: the context is current and the target's framebuffer bound.
        unsafe {
            let bg = background.map(|c| f32::from(c) / 255.0);
            gl.clear_buffer_f32_slice(glow::COLOR, 0, &bg);
            gl.clear_buffer_u32_slice(glow::COLOR, 1, &[0; 4]);
            gl.clear_buffer_f32_slice(glow::DEPTH, 0, &[1.0]);
        }
        ctx.check_error("making the offscreen framebuffer")?;
        Ok(target)
    }

    /// Binds the framebuffer again with the draw state of the module docs (after work
    /// that bound another one, or changed the state).
    ///
    /// # Errors
    /// A GL failure.
    pub fn bind(&self) -> Result<(), GpuError> {
        self.ctx.make_current()?;
        let gl = self.ctx.gl();
        // SAFETY: the context is current and the framebuffer one of its objects.
        unsafe {
            gl.bind_framebuffer(glow::FRAMEBUFFER, Some(self.fbo));
            gl.viewport(0, 0, self.width as i32, self.height as i32);
            gl.disable(glow::SCISSOR_TEST);
            gl.disable(glow::RASTERIZER_DISCARD);
            apply_state(gl, &State::default());
        }
        self.ctx.check_error("binding the offscreen framebuffer")
    }

    /// Reads colour, depth and ids back.
    ///
    /// # Errors
    /// A GL failure.
    pub fn read_back(&self) -> Result<GpuImage, GpuError> {
        self.ctx.make_current()?;
        let gl = self.ctx.gl();
        let (width, height) = (self.width, self.height);
        let n = width as usize * height as usize;
        let mut color = vec![0u8; n * 4];
        let mut depth_bytes = vec![0u8; n * 4];
        let mut id_bytes = vec![0u8; n * 4];
        // SAFETY: the context is current; the slices outlive the calls and hold
        // width * height pixels of the formats read.
        unsafe {
            gl.bind_framebuffer(glow::FRAMEBUFFER, Some(self.fbo));
            gl.pixel_store_i32(glow::PACK_ALIGNMENT, 1);
            gl.read_buffer(glow::COLOR_ATTACHMENT0);
            gl.read_pixels(
                0,
                0,
                width as i32,
                height as i32,
                glow::RGBA,
                glow::UNSIGNED_BYTE,
                glow::PixelPackData::Slice(Some(&mut color)),
            );
            gl.read_buffer(glow::COLOR_ATTACHMENT1);
            gl.read_pixels(
                0,
                0,
                width as i32,
                height as i32,
                glow::RED_INTEGER,
                glow::UNSIGNED_INT,
                glow::PixelPackData::Slice(Some(&mut id_bytes)),
            );
            gl.read_pixels(
                0,
                0,
                width as i32,
                height as i32,
                glow::DEPTH_COMPONENT,
                glow::FLOAT,
                glow::PixelPackData::Slice(Some(&mut depth_bytes)),
            );
        }
        self.ctx
            .check_error("reading back the offscreen framebuffer")?;
        let words = |b: &[u8]| -> [u8; 4] { [b[0], b[1], b[2], b[3]] };
        Ok(GpuImage {
            width,
            height,
            color: color.chunks_exact(4).map(words).collect(),
            depth: depth_bytes
                .chunks_exact(4)
                .map(|b| f32::from_ne_bytes(words(b)))
                .collect(),
            ids: id_bytes
                .chunks_exact(4)
                .map(|b| u32::from_ne_bytes(words(b)))
                .collect(),
        })
    }

    /// Pixels per row.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Rows.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }
}

/// Sets the GL's fixed-function state to the CPU pipeline's `state` (depth test and
/// function, depth and colour masks, src-over blending, back-face culling): the one
/// translation of [`State`] both paths share, so that a multi-pass layer is drawn with
/// the same passes on each. Point size and polygon mode are left to the layers that use
/// them.
///
/// # Safety
/// The context must be current.
pub(super) unsafe fn apply_state(gl: &glow::Context, state: &State) {
    // SAFETY: state setters only; the caller made the context current.
    unsafe {
        if state.depth_test {
            gl.enable(glow::DEPTH_TEST);
        } else {
            gl.disable(glow::DEPTH_TEST);
        }
        gl.depth_func(match state.depth_func {
            DepthFunc::Less => glow::LESS,
            DepthFunc::LessEqual => glow::LEQUAL,
        });
        gl.depth_mask(state.depth_write);
        let c = state.color_write;
        gl.color_mask(c, c, c, c);
        if state.blend {
            gl.enable(glow::BLEND);
            gl.blend_equation(glow::FUNC_ADD);
            gl.blend_func(glow::SRC_ALPHA, glow::ONE_MINUS_SRC_ALPHA);
        } else {
            gl.disable(glow::BLEND);
        }
        if state.cull_back {
            gl.enable(glow::CULL_FACE);
            gl.cull_face(glow::BACK);
        } else {
            gl.disable(glow::CULL_FACE);
        }
    }
}
