//! The GPU path: headless OpenGL through EGL, used to check that what a real GL
//! implementation does agrees with the CPU oracle.
//!
//! - [`context`]: an OpenGL 4.5 core context with no window system ([`GlContext`]).
//! - [`capture`]: the tessellation primitive generator's output, recorded by transform
//!   feedback ([`TessCapture`]), for bit-exact comparison with [`crate::tess`].
//! - [`target`]: the offscreen framebuffer every program draws into, and its read-back.
//! - [`glyph`], [`surface`], [`points`]: the programs' GLSL twins drawn into the bound
//!   target; [`glyph_stages`], [`surface_stages`]: their stage outputs captured for the
//!   check.
//! - [`scene`]: a scene's layers, composed in one target.
//!
//! Machines without EGL or GL 4.5 still build and run the CPU tests: GPU tests call
//! [`context_or_skip`], which skips loudly, unless [`REQUIRE_GL_ENV`] is set to `1`
//! (as CI does where GL is known to exist) so that a broken GL cannot pass as a skip.

pub mod capture;
pub mod context;
pub mod feedback;
pub mod glyph;
pub mod glyph_stages;
mod objects;
pub mod points;
pub mod program;
pub mod scene;
pub mod shared;
pub mod surface;
pub mod surface_overlay;
pub mod surface_stages;
pub mod target;

use std::io::Write;

pub use capture::TessCapture;
pub use context::{GlContext, GpuError, Platform, PlatformSkip};

/// Env var that turns a missing GL into a failure in tests/CI.
pub const REQUIRE_GL_ENV: &str = "DUNETESS_REQUIRE_GL";

/// Env var naming the GL implementation the tests must get, as the start of its
/// renderer string (`zink`): CI's second run over GL on Vulkan sets it, so that a
/// context that fell back to another implementation fails there instead of checking
/// llvmpipe twice.
pub const REQUIRE_RENDERER_ENV: &str = "DUNETESS_REQUIRE_RENDERER";

/// For tests: `Some(ctx)` if GL is available. If not, panics with the error when
/// `DUNETESS_REQUIRE_GL=1`, else prints a loud warning to stderr and returns `None`.
/// Panics too when [`REQUIRE_RENDERER_ENV`] names another implementation than the one
/// the context got.
pub fn context_or_skip(test_name: &str) -> Option<GlContext> {
    match GlContext::new() {
        Ok(ctx) => {
            if let Some(want) = std::env::var(REQUIRE_RENDERER_ENV)
                .ok()
                .filter(|w| !w.trim().is_empty())
            {
                assert!(
                    ctx.renderer().starts_with(want.trim()),
                    "{test_name}: {REQUIRE_RENDERER_ENV}={want} but the GL context is {}",
                    ctx.renderer()
                );
            }
            Some(ctx)
        }
        Err(e) => {
            if gl_required() {
                panic!("{test_name}: OpenGL is required ({REQUIRE_GL_ENV}=1) but unavailable: {e}");
            }
            say_loudly(&format!(
                "SKIPPED: no OpenGL for test '{test_name}'\n\
                 reason: {e}\n\
                 This test checked nothing. Set {REQUIRE_GL_ENV}=1 to make a\n\
                 missing OpenGL fail instead of skip."
            ));
            None
        }
    }
}

/// Whether [`REQUIRE_GL_ENV`] is `1`: a test that cannot check what it exists for must
/// then fail instead of skipping.
#[must_use]
pub fn gl_required() -> bool {
    std::env::var(REQUIRE_GL_ENV).is_ok_and(|v| v.trim() == "1")
}

/// Writes `text` in a banner to the stderr handle: not with `eprintln!`, which the test
/// harness captures and hides for passing tests, because a test that checked nothing (or
/// less than its name says) must be seen.
pub fn say_loudly(text: &str) {
    let bar = "*".repeat(60);
    let _ = writeln!(std::io::stderr(), "\n{bar}\n{text}\n{bar}\n");
}
