//! The GL objects of one piece of GL work, held together so that every path out of it,
//! an error included, deletes them: GL has no ownership, and a context that lives for
//! a whole test run would otherwise collect the leftovers of every failed draw.

use glow::HasContext;

use super::context::GpuError;
use super::program::created;

/// GL objects deleted together on drop.
pub(super) struct Objects<'a> {
    gl: &'a glow::Context,
    programs: Vec<glow::Program>,
    vaos: Vec<glow::VertexArray>,
    buffers: Vec<glow::Buffer>,
    renderbuffers: Vec<glow::Renderbuffer>,
    fbos: Vec<glow::Framebuffer>,
    queries: Vec<glow::Query>,
}

impl Drop for Objects<'_> {
    fn drop(&mut self) {
        // SAFETY: every object was created on this context, which is current.
        unsafe {
            for &p in &self.programs {
                self.gl.delete_program(p);
            }
            for &v in &self.vaos {
                self.gl.delete_vertex_array(v);
            }
            for &b in &self.buffers {
                self.gl.delete_buffer(b);
            }
            if !self.fbos.is_empty() {
                self.gl.bind_framebuffer(glow::FRAMEBUFFER, None);
            }
            for &f in &self.fbos {
                self.gl.delete_framebuffer(f);
            }
            for &r in &self.renderbuffers {
                self.gl.delete_renderbuffer(r);
            }
            for &q in &self.queries {
                self.gl.delete_query(q);
            }
        }
    }
}

impl<'a> Objects<'a> {
    pub(super) fn new(gl: &'a glow::Context) -> Objects<'a> {
        Objects {
            gl,
            programs: Vec::new(),
            vaos: Vec::new(),
            buffers: Vec::new(),
            renderbuffers: Vec::new(),
            fbos: Vec::new(),
            queries: Vec::new(),
        }
    }

    /// Takes `program` over, to be deleted with the others.
    pub(super) fn adopt_program(&mut self, program: glow::Program) -> glow::Program {
        self.programs.push(program);
        program
    }

    /// A new vertex array.
    pub(super) fn vertex_array(&mut self) -> Result<glow::VertexArray, GpuError> {
        // SAFETY: the context is current (every caller made it so).
        let v = created("vertex array", unsafe { self.gl.create_vertex_array() })?;
        self.vaos.push(v);
        Ok(v)
    }

    /// A new renderbuffer.
    pub(super) fn renderbuffer(&mut self) -> Result<glow::Renderbuffer, GpuError> {
        // SAFETY: the context is current (every caller made it so).
        let r = created("renderbuffer", unsafe { self.gl.create_renderbuffer() })?;
        self.renderbuffers.push(r);
        Ok(r)
    }

    /// A new framebuffer.
    pub(super) fn framebuffer(&mut self) -> Result<glow::Framebuffer, GpuError> {
        // SAFETY: the context is current (every caller made it so).
        let f = created("framebuffer", unsafe { self.gl.create_framebuffer() })?;
        self.fbos.push(f);
        Ok(f)
    }

    /// A new buffer.
    pub(super) fn buffer(&mut self) -> Result<glow::Buffer, GpuError> {
        // SAFETY: the context is current (every caller made it so).
        let b = created("buffer", unsafe { self.gl.create_buffer() })?;
        self.buffers.push(b);
        Ok(b)
    }

    /// A new query.
    pub(super) fn query(&mut self) -> Result<glow::Query, GpuError> {
        // SAFETY: the context is current (every caller made it so).
        let q = created("query", unsafe { self.gl.create_query() })?;
        self.queries.push(q);
        Ok(q)
    }
}
