//! Shader compilation and linking, shared by every GL program of the project: errors
//! carry the stage's name, its info log and its source, and no shader or half-built
//! program outlives a failure.

use glow::HasContext;

use super::{GlContext, GpuError};

/// A GL object or the error of making it.
pub fn created<T>(what: &'static str, r: Result<T, String>) -> Result<T, GpuError> {
    r.map_err(|error| GpuError::ObjectCreation { what, error })
}

/// Compiles `stages` (`(shader type, stage name for errors, source)`) and links them
/// into `name`, recording `feedback` varyings (interleaved) when there are any.
pub fn link(
    ctx: &GlContext,
    name: &str,
    stages: &[(u32, &'static str, &str)],
    feedback: &[&str],
) -> Result<glow::Program, GpuError> {
    let gl = ctx.gl();
    // SAFETY: the context is current; shaders are deleted on every path and the program
    // on every failing one.
    unsafe {
        let program = created("program", gl.create_program())?;
        let mut shaders = Vec::new();
        let cleanup = |shaders: &[glow::Shader]| {
            for &s in shaders {
                gl.detach_shader(program, s);
                gl.delete_shader(s);
            }
        };
        for &(ty, stage, source) in stages {
            let shader = match gl.create_shader(ty) {
                Ok(s) => s,
                Err(error) => {
                    cleanup(&shaders);
                    gl.delete_program(program);
                    return Err(GpuError::ObjectCreation {
                        what: "shader",
                        error,
                    });
                }
            };
            gl.shader_source(shader, source);
            gl.compile_shader(shader);
            if !gl.get_shader_compile_status(shader) {
                let log = gl.get_shader_info_log(shader);
                gl.delete_shader(shader);
                cleanup(&shaders);
                gl.delete_program(program);
                return Err(GpuError::ShaderCompile {
                    stage,
                    log,
                    code: source.to_string(),
                });
            }
            gl.attach_shader(program, shader);
            shaders.push(shader);
        }
        if !feedback.is_empty() {
            gl.transform_feedback_varyings(program, feedback, glow::INTERLEAVED_ATTRIBS);
        }
        gl.link_program(program);
        let linked = gl.get_program_link_status(program);
        cleanup(&shaders);
        if !linked {
            let log = gl.get_program_info_log(program);
            gl.delete_program(program);
            return Err(GpuError::Link {
                program: name.to_string(),
                log,
            });
        }
        Ok(program)
    }
}

/// Makes `fbo` a complete 1x1 RGBA8 framebuffer backed by `rbo`, and binds it: a draw
/// with the rasterizer discarded (a capture) still needs a complete framebuffer, and a
/// surfaceless context has no default one. The caller owns both objects.
///
/// # Safety
/// The context must be current, and `fbo` and `rbo` objects of it.
pub unsafe fn bind_one_pixel_target(
    gl: &glow::Context,
    fbo: glow::Framebuffer,
    rbo: glow::Renderbuffer,
) -> Result<(), GpuError> {
    // SAFETY: as the caller promises.
    unsafe {
        gl.bind_renderbuffer(glow::RENDERBUFFER, Some(rbo));
        gl.renderbuffer_storage(glow::RENDERBUFFER, glow::RGBA8, 1, 1);
        gl.bind_framebuffer(glow::FRAMEBUFFER, Some(fbo));
        gl.framebuffer_renderbuffer(
            glow::FRAMEBUFFER,
            glow::COLOR_ATTACHMENT0,
            glow::RENDERBUFFER,
            Some(rbo),
        );
        let status = gl.check_framebuffer_status(glow::FRAMEBUFFER);
        if status != glow::FRAMEBUFFER_COMPLETE {
            return Err(GpuError::Framebuffer(status));
        }
    }
    Ok(())
}
