//! A headless OpenGL 4.5 core context through EGL, with no window system.
//!
//! The GPU path runs in CI on machines without a display, so the context is made on an
//! EGL platform that needs none: the device platform (`EGL_EXT_platform_device`) when it
//! offers a hardware device, otherwise Mesa's surfaceless platform
//! (`EGL_MESA_platform_surfaceless`), which gives llvmpipe. libEGL is loaded at run time
//! so that the crate builds and its CPU tests run where no EGL is installed; a missing
//! library is then an ordinary [`GpuError`], never a link failure or a panic.
//!
//! A context without surfaces has no default framebuffer, so users bind their own FBO
//! before drawing (transform feedback draws included).

use std::collections::HashMap;
use std::ffi::{CStr, c_char, c_void};
use std::marker::PhantomData;
use std::sync::Mutex;

use glow::HasContext;
use khronos_egl as egl;

use crate::tess::TessParams;

/// Env var that picks the EGL platform: `device`, `surfaceless` or `auto` (the default:
/// a hardware device if one works, else surfaceless). Forcing `surfaceless` on a machine
/// with a GPU is how one compares against llvmpipe there.
pub const PLATFORM_ENV: &str = "DUNETESS_EGL_PLATFORM";

const PLATFORM_DEVICE_EXT: egl::Enum = 0x313F;
const PLATFORM_SURFACELESS_MESA: egl::Enum = 0x31DD;
const DRM_DEVICE_FILE_EXT: egl::Int = 0x3233;
const RENDERER_EXT: egl::Int = 0x335F;

/// The smallest `GL_MAX_TESS_GEN_LEVEL` the project accepts: GL 4.5's required minimum,
/// and the level the glyph program and the tessellation tests reach.
pub const REQUIRED_TESS_GEN_LEVEL: i32 = 64;

/// An EGL platform a context was tried or made on, for errors and reports: `device`
/// with the device's name where EGL gives one, or `surfaceless`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Platform {
    /// `device` or `surfaceless`.
    pub name: &'static str,
    /// The EGL device's name or DRM node, on the device platform.
    pub device: Option<String>,
}

impl std::fmt::Display for Platform {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.device {
            Some(d) => write!(f, "{} ({d})", self.name),
            None => f.write_str(self.name),
        }
    }
}

/// Why a platform that was asked for was not even tried.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PlatformSkip {
    /// The client extensions lack `EGL_EXT_platform_device`.
    #[error("EGL_EXT_platform_device not offered")]
    NoDeviceExtension,
    /// The device platform lists no device beyond Mesa's software one.
    #[error("device platform: no hardware device")]
    NoHardwareDevice,
    /// The client extensions lack device enumeration.
    #[error("device platform: no EGL_EXT_device_enumeration")]
    NoDeviceEnumeration,
    /// An entry point the device platform needs is missing.
    #[error("device platform: no {function}")]
    MissingFunction {
        /// The EGL function.
        function: &'static str,
    },
    /// `eglQueryDevicesEXT` returned false.
    #[error("device platform: eglQueryDevicesEXT failed")]
    DeviceQuery,
    /// The client extensions lack `EGL_MESA_platform_surfaceless`.
    #[error("EGL_MESA_platform_surfaceless not offered")]
    NoSurfacelessExtension,
}

/// What went wrong while making a context or running GL work on it.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// libEGL could not be loaded, or offers less than EGL 1.4.
    #[error("EGL library not found or unusable (libEGL.so.1): {0}")]
    LibraryNotFound(#[source] egl::LoadError<libloading::Error>),
    /// [`PLATFORM_ENV`] names no platform.
    #[error(
        "no usable EGL platform/display: {PLATFORM_ENV}='{value}': expected device, surfaceless or auto"
    )]
    PlatformChoice {
        /// The variable's value.
        value: String,
    },
    /// No platform that was asked for is offered.
    #[error("no usable EGL platform/display: {}", join(.skipped))]
    NoPlatform {
        /// Why each platform asked for was left out.
        skipped: Vec<PlatformSkip>,
    },
    /// `eglGetPlatformDisplay` (or its EXT form) gave no display.
    #[error(
        "no usable EGL platform/display: {platform}: {function}(0x{platform_enum:X}): {}",
        egl_error(.error)
    )]
    GetDisplay {
        /// The platform tried.
        platform: Platform,
        /// The EGL function called.
        function: &'static str,
        /// The `EGL_PLATFORM_*` enum passed to it.
        platform_enum: u32,
        /// EGL's error, where it set one.
        error: Option<egl::Error>,
    },
    /// EGL 1.4 without `eglGetPlatformDisplayEXT`: no platform display can be made.
    #[error("no usable EGL platform/display: {platform}: EGL 1.4 without eglGetPlatformDisplayEXT")]
    NoGetPlatformDisplay {
        /// The platform tried.
        platform: Platform,
    },
    /// Every platform tried failed; each failure in the order tried.
    #[error("no usable EGL platform/display: {}", join(.0))]
    AllPlatformsFailed(Vec<GpuError>),
    /// `eglInitialize` failed.
    #[error("eglInitialize failed on the {platform} platform: {error}")]
    Initialize {
        /// The platform tried.
        platform: Platform,
        /// EGL's error.
        error: egl::Error,
    },
    /// No config renders with OpenGL.
    #[error("no EGL config with OpenGL support on the {platform} platform: {}", config_error(.error))]
    NoConfig {
        /// The platform tried.
        platform: Platform,
        /// EGL's error; `None` where the query succeeded but matched no config.
        error: Option<egl::Error>,
    },
    /// Binding the OpenGL API or creating the 4.5 core context failed.
    #[error(
        "could not create an OpenGL 4.5 core context on the {platform} platform: {function}: {error}"
    )]
    ContextCreation {
        /// The platform tried.
        platform: Platform,
        /// The EGL call that failed.
        function: &'static str,
        /// EGL's error.
        error: egl::Error,
    },
    /// `eglMakeCurrent` failed.
    #[error("eglMakeCurrent failed on the {platform} platform: {error}")]
    MakeCurrent {
        /// The context's platform.
        platform: Platform,
        /// EGL's error.
        error: egl::Error,
    },
    /// The context is older than OpenGL 4.5 core, or an ES context.
    #[error("OpenGL implementation unsuitable: need OpenGL 4.5 core, got '{version}' ({renderer})")]
    OldVersion {
        /// `GL_VERSION`.
        version: String,
        /// `GL_RENDERER`.
        renderer: String,
    },
    /// The primitive generator stops below [`REQUIRED_TESS_GEN_LEVEL`].
    #[error(
        "OpenGL implementation unsuitable: GL_MAX_TESS_GEN_LEVEL is {max_level} (< {REQUIRED_TESS_GEN_LEVEL}) on {renderer}"
    )]
    TessGenLevel {
        /// `GL_MAX_TESS_GEN_LEVEL`.
        max_level: i32,
        /// `GL_RENDERER`.
        renderer: String,
    },
    /// A stage sees fewer shader storage blocks than a program binds to it.
    #[error(
        "OpenGL implementation unsuitable: the {stage} stage of the {program} program reads {needed} shader storage blocks, {renderer} offers {available}"
    )]
    StorageBlocks {
        /// The program.
        program: &'static str,
        /// The stage.
        stage: &'static str,
        /// Blocks the stage declares.
        needed: i32,
        /// `GL_MAX_*_SHADER_STORAGE_BLOCKS` for the stage.
        available: i32,
        /// `GL_RENDERER`.
        renderer: String,
    },
    /// A buffer larger than one shader storage block may be.
    #[error(
        "{what} takes {bytes} bytes, above the {max} bytes of GL_MAX_SHADER_STORAGE_BLOCK_SIZE on {renderer}"
    )]
    StorageBlockSize {
        /// The buffer.
        what: &'static str,
        /// Its size.
        bytes: usize,
        /// `GL_MAX_SHADER_STORAGE_BLOCK_SIZE`.
        max: i64,
        /// `GL_RENDERER`.
        renderer: String,
    },
    /// A `glCreate*` call failed; `error` is glow's report of it.
    #[error("could not create GL object ({what}): {error}")]
    ObjectCreation {
        /// The kind of object.
        what: &'static str,
        /// What glow reported.
        error: String,
    },
    /// A shader did not compile.
    #[error("{stage} shader failed to compile:\n{log}\n--- source ---\n{code}")]
    ShaderCompile {
        /// The stage's name.
        stage: &'static str,
        /// The GL's info log.
        log: String,
        /// The source compiled.
        code: String,
    },
    /// A program did not link.
    #[error("program '{program}' failed to link:\n{log}")]
    Link {
        /// The program's name.
        program: String,
        /// The GL's info log.
        log: String,
    },
    /// A linked program lacks a uniform its user sets (the GL optimised it out, or the
    /// source lost it).
    #[error("program '{program}': uniform {uniform} is not active")]
    InactiveUniform {
        /// The program's name.
        program: String,
        /// The uniform's name.
        uniform: &'static str,
    },
    /// A framebuffer object is incomplete.
    #[error("incomplete framebuffer (status 0x{0:04X})")]
    Framebuffer(u32),
    /// `glGetError` reported an error.
    #[error("GL error {} (0x{code:04X}) {during}", gl_error_name(*.code))]
    Gl {
        /// The first error code reported.
        code: u32,
        /// When it was seen: the GL work just done.
        during: String,
    },
    /// One patch alone fills the largest feedback buffer the capture allows.
    #[error(
        "transform feedback capture failed: one patch fills {capacity} bytes of feedback buffer: {patch:?}"
    )]
    FeedbackFull {
        /// The buffer's size in bytes when it was filled.
        capacity: usize,
        /// The patch drawn.
        patch: TessParams,
    },
    /// The GL counts more primitives written than the buffer holds.
    #[error(
        "transform feedback capture failed: GL reports {written} bytes written into a {capacity} byte buffer"
    )]
    FeedbackCount {
        /// Bytes the primitives-written queries add up to.
        written: usize,
        /// The buffer's size in bytes.
        capacity: usize,
    },
}

/// A list of errors as one line, for the variants that collect several.
fn join<T: std::fmt::Display>(items: &[T]) -> String {
    items
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}

fn egl_error(error: &Option<egl::Error>) -> String {
    error.map_or("no error code".to_string(), |e| e.to_string())
}

fn config_error(error: &Option<egl::Error>) -> String {
    error.map_or("no matching config".to_string(), |e| e.to_string())
}

/// The name of a `glGetError` code.
pub fn gl_error_name(code: u32) -> &'static str {
    match code {
        glow::INVALID_ENUM => "GL_INVALID_ENUM",
        glow::INVALID_VALUE => "GL_INVALID_VALUE",
        glow::INVALID_OPERATION => "GL_INVALID_OPERATION",
        glow::INVALID_FRAMEBUFFER_OPERATION => "GL_INVALID_FRAMEBUFFER_OPERATION",
        glow::OUT_OF_MEMORY => "GL_OUT_OF_MEMORY",
        glow::STACK_UNDERFLOW => "GL_STACK_UNDERFLOW",
        glow::STACK_OVERFLOW => "GL_STACK_OVERFLOW",
        glow::CONTEXT_LOST => "GL_CONTEXT_LOST",
        _ => "unknown GL error",
    }
}

// eglGetPlatformDisplay returns the same EGLDisplay for the same platform and native
// display, so contexts made on different threads (parallel tests) share it. EGL 1.5 has
// no initialize reference count: the first eglTerminate would pull the display from
// under the others. Count users here and terminate with the last one.
static DISPLAY_USERS: Mutex<Option<HashMap<usize, usize>>> = Mutex::new(None);

type Egl = egl::DynamicInstance<egl::EGL1_4>;
type QueryDevices =
    unsafe extern "system" fn(egl::Int, *mut *mut c_void, *mut egl::Int) -> egl::Boolean;
type QueryDeviceString = unsafe extern "system" fn(*mut c_void, egl::Int) -> *const c_char;
type GetPlatformDisplayExt =
    unsafe extern "system" fn(egl::Enum, *mut c_void, *const egl::Int) -> egl::EGLDisplay;

/// A current OpenGL 4.5 core context with no surface.
///
/// Not `Send`: an EGL context is current on the thread that made it, and GL calls made
/// through it from another thread would go to whatever is current there.
pub struct GlContext {
    gl: glow::Context,
    egl: Egl,
    display: egl::Display,
    context: egl::Context,
    platform: Platform,
    renderer: String,
    version: String,
    vendor: String,
    max_tess_gen_level: i32,
    _not_send: PhantomData<*const ()>,
}

/// One display to try.
struct Candidate {
    platform: Platform,
    native: *mut c_void,
}

impl GlContext {
    /// Loads libEGL, picks a platform (see [`PLATFORM_ENV`]), makes a 4.5 core context
    /// and makes it current on this thread.
    pub fn new() -> Result<GlContext, GpuError> {
        let choice = std::env::var(PLATFORM_ENV).unwrap_or_default();
        Self::on_platform(&choice)
    }

    /// As [`GlContext::new`], on Mesa's surfaceless platform whatever [`PLATFORM_ENV`]
    /// says: on a machine with a GPU whose driver takes the device platform, this is
    /// where Mesa's software rasterizer (llvmpipe) still answers.
    pub fn surfaceless() -> Result<GlContext, GpuError> {
        Self::on_platform("surfaceless")
    }

    /// The context on `choice`: `device`, `surfaceless`, or `auto` / empty (the device
    /// platform's hardware first, then surfaceless).
    fn on_platform(choice: &str) -> Result<GlContext, GpuError> {
        // SAFETY: libEGL is a system library following the EGL ABI.
        let egl = unsafe { Egl::load_required() }.map_err(GpuError::LibraryNotFound)?;
        let client_ext = egl
            .query_string(None, egl::EXTENSIONS)
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let has = |name: &str| client_ext.split_whitespace().any(|e| e == name);

        let (want_device, want_surfaceless) = match choice {
            "" | "auto" => (true, true),
            "device" => (true, false),
            "surfaceless" => (false, true),
            other => {
                return Err(GpuError::PlatformChoice {
                    value: other.to_string(),
                });
            }
        };

        let mut candidates = Vec::new();
        let mut skipped = Vec::new();
        if want_device {
            if has("EGL_EXT_platform_device") {
                match hardware_devices(&egl, &client_ext) {
                    Ok(devs) if devs.is_empty() => skipped.push(PlatformSkip::NoHardwareDevice),
                    Ok(devs) => candidates.extend(devs),
                    Err(skip) => skipped.push(skip),
                }
            } else {
                skipped.push(PlatformSkip::NoDeviceExtension);
            }
        }
        if want_surfaceless {
            if has("EGL_MESA_platform_surfaceless") {
                candidates.push(Candidate {
                    platform: Platform {
                        name: "surfaceless",
                        device: None,
                    },
                    native: std::ptr::null_mut(),
                });
            } else {
                skipped.push(PlatformSkip::NoSurfacelessExtension);
            }
        }
        if candidates.is_empty() {
            return Err(GpuError::NoPlatform { skipped });
        }

        // A hardware device that fails (old driver, no 4.5) should not hide a working
        // software fallback; report every failure only when nothing works.
        let mut errors: Vec<GpuError> = Vec::new();
        for c in candidates {
            match Self::on_candidate(&egl, &c) {
                Ok((display, context, gl)) => {
                    return Self::finish(egl, display, context, gl, c);
                }
                Err(e) => errors.push(e),
            }
        }
        if errors.len() == 1 {
            Err(errors.pop().unwrap())
        } else {
            Err(GpuError::AllPlatformsFailed(errors))
        }
    }

    fn on_candidate(
        egl: &Egl,
        c: &Candidate,
    ) -> Result<(egl::Display, egl::Context, glow::Context), GpuError> {
        let platform = || c.platform.clone();
        let platform_enum = if c.platform.name == "device" {
            PLATFORM_DEVICE_EXT
        } else {
            PLATFORM_SURFACELESS_MESA
        };
        let display = platform_display(egl, &c.platform, platform_enum, c.native)?;

        {
            let mut users = DISPLAY_USERS.lock().unwrap_or_else(|p| p.into_inner());
            egl.initialize(display)
                .map_err(|error| GpuError::Initialize {
                    platform: platform(),
                    error,
                })?;
            *users
                .get_or_insert_with(HashMap::new)
                .entry(display.as_ptr() as usize)
                .or_insert(0) += 1;
        }
        let release_display = || release_display(egl, display);

        let made = (|| {
            egl.bind_api(egl::OPENGL_API)
                .map_err(|error| GpuError::ContextCreation {
                    platform: platform(),
                    function: "eglBindAPI(EGL_OPENGL_API)",
                    error,
                })?;
            let config = choose_config(egl, display).map_err(|error| GpuError::NoConfig {
                platform: platform(),
                error,
            })?;
            let attribs = [
                egl::CONTEXT_MAJOR_VERSION,
                4,
                egl::CONTEXT_MINOR_VERSION,
                5,
                egl::CONTEXT_OPENGL_PROFILE_MASK,
                egl::CONTEXT_OPENGL_CORE_PROFILE_BIT,
                egl::NONE,
            ];
            let context = egl
                .create_context(display, config, None, &attribs)
                .map_err(|error| GpuError::ContextCreation {
                    platform: platform(),
                    function: "eglCreateContext",
                    error,
                })?;
            if let Err(error) = egl.make_current(display, None, None, Some(context)) {
                let _ = egl.destroy_context(display, context);
                return Err(GpuError::MakeCurrent {
                    platform: platform(),
                    error,
                });
            }
            // SAFETY: the context is current; the loader returns entry points of the
            // library that made it, or null for ones it lacks (glow then panics only if
            // such a function is called, and we call none beyond 4.5 core).
            let gl = unsafe {
                glow::Context::from_loader_function(|name| {
                    egl.get_proc_address(name)
                        .map_or(std::ptr::null(), |f| f as *const c_void)
                })
            };
            Ok((context, gl))
        })();
        match made {
            Ok((context, gl)) => Ok((display, context, gl)),
            Err(e) => {
                release_display();
                Err(e)
            }
        }
    }

    fn finish(
        egl: Egl,
        display: egl::Display,
        context: egl::Context,
        gl: glow::Context,
        c: Candidate,
    ) -> Result<GlContext, GpuError> {
        // SAFETY: the context is current on this thread.
        let (renderer, version, vendor, max_level) = unsafe {
            (
                gl.get_parameter_string(glow::RENDERER),
                gl.get_parameter_string(glow::VERSION),
                gl.get_parameter_string(glow::VENDOR),
                gl.get_parameter_i32(glow::MAX_TESS_GEN_LEVEL),
            )
        };
        let ctx = GlContext {
            gl,
            egl,
            display,
            context,
            platform: c.platform,
            renderer,
            version,
            vendor,
            max_tess_gen_level: max_level,
            _not_send: PhantomData,
        };
        // From here on, Drop cleans up on every error path.
        let v = ctx.gl.version();
        if (v.major, v.minor) < (4, 5) || v.is_embedded {
            return Err(GpuError::OldVersion {
                version: ctx.version.clone(),
                renderer: ctx.renderer.clone(),
            });
        }
        if ctx.max_tess_gen_level < REQUIRED_TESS_GEN_LEVEL {
            return Err(GpuError::TessGenLevel {
                max_level: ctx.max_tess_gen_level,
                renderer: ctx.renderer.clone(),
            });
        }
        ctx.check_error("after context creation")?;
        Ok(ctx)
    }

    /// The GL function table. GL calls through it go to the context current on this
    /// thread; call [`GlContext::make_current`] first when several contexts coexist.
    pub fn gl(&self) -> &glow::Context {
        &self.gl
    }

    /// `GL_RENDERER`, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
    pub fn renderer(&self) -> &str {
        &self.renderer
    }

    /// `GL_VERSION`, e.g. "4.5 (Core Profile) Mesa 22.3.6".
    pub fn version(&self) -> &str {
        &self.version
    }

    /// `GL_VENDOR`.
    pub fn vendor(&self) -> &str {
        &self.vendor
    }

    /// The EGL platform the context lives on: "device" or "surfaceless".
    pub fn platform(&self) -> &str {
        self.platform.name
    }

    /// The EGL device's name or DRM node, on the device platform.
    pub fn device_name(&self) -> Option<&str> {
        self.platform.device.as_deref()
    }

    /// `GL_MAX_TESS_GEN_LEVEL`: levels above it are clamped by the generator.
    pub fn max_tess_gen_level(&self) -> i32 {
        self.max_tess_gen_level
    }

    /// Makes this context current on the calling thread if it is not already.
    pub fn make_current(&self) -> Result<(), GpuError> {
        if self.egl.get_current_context().map(|c| c.as_ptr()) == Some(self.context.as_ptr()) {
            return Ok(());
        }
        self.egl
            .make_current(self.display, None, None, Some(self.context))
            .map_err(|error| GpuError::MakeCurrent {
                platform: self.platform.clone(),
                error,
            })
    }

    /// Returns the pending `glGetError` (all of them are drained) as an error that says
    /// when it was seen.
    pub fn check_error(&self, during: &str) -> Result<(), GpuError> {
        let mut first = None;
        // A GL may queue several flags; drain them so the next check starts clean.
        for _ in 0..16 {
            // SAFETY: plain query on the current context.
            let code = unsafe { self.gl.get_error() };
            if code == glow::NO_ERROR {
                break;
            }
            first.get_or_insert(code);
        }
        match first {
            None => Ok(()),
            Some(code) => Err(GpuError::Gl {
                code,
                during: during.to_string(),
            }),
        }
    }
}

impl std::fmt::Debug for GlContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GlContext")
            .field("platform", &self.platform.name)
            .field("device", &self.platform.device)
            .field("renderer", &self.renderer)
            .field("version", &self.version)
            .finish()
    }
}

impl Drop for GlContext {
    fn drop(&mut self) {
        if self.egl.get_current_context().map(|c| c.as_ptr()) == Some(self.context.as_ptr()) {
            let _ = self.egl.make_current(self.display, None, None, None);
        }
        let _ = self.egl.destroy_context(self.display, self.context);
        let _ = self.egl.release_thread();
        release_display(&self.egl, self.display);
    }
}

fn release_display(egl: &Egl, display: egl::Display) {
    let mut users = DISPLAY_USERS.lock().unwrap_or_else(|p| p.into_inner());
    let map = users.get_or_insert_with(HashMap::new);
    let key = display.as_ptr() as usize;
    let last = match map.get_mut(&key) {
        Some(n) if *n > 1 => {
            *n -= 1;
            false
        }
        _ => {
            map.remove(&key);
            true
        }
    };
    if last {
        let _ = egl.terminate(display);
    }
}

fn platform_display(
    egl: &Egl,
    platform: &Platform,
    platform_enum: egl::Enum,
    native: *mut c_void,
) -> Result<egl::Display, GpuError> {
    let failed = |function, error| GpuError::GetDisplay {
        platform: platform.clone(),
        function,
        platform_enum,
        error,
    };
    if let Some(egl15) = egl.upcast::<egl::EGL1_5>() {
        // SAFETY: `native` is null (surfaceless) or an EGLDeviceEXT from eglQueryDevicesEXT.
        return unsafe { egl15.get_platform_display(platform_enum, native, &[egl::ATTRIB_NONE]) }
            .map_err(|e| failed("eglGetPlatformDisplay", Some(e)));
    }
    let f = egl
        .get_proc_address("eglGetPlatformDisplayEXT")
        .ok_or_else(|| GpuError::NoGetPlatformDisplay {
            platform: platform.clone(),
        })?;
    // SAFETY: the signature is the one EGL_EXT_platform_base defines.
    let f: GetPlatformDisplayExt = unsafe { std::mem::transmute(f) };
    let attribs = [egl::NONE];
    // SAFETY: as above; the attribute list is terminated.
    let d = unsafe { f(platform_enum, native, attribs.as_ptr()) };
    if d.is_null() {
        Err(failed("eglGetPlatformDisplayEXT", egl.get_error()))
    } else {
        // SAFETY: non-null display from EGL.
        Ok(unsafe { egl::Display::from_ptr(d) })
    }
}

/// The EGL devices that are not Mesa's software device, in EGL's order.
fn hardware_devices(egl: &Egl, client_ext: &str) -> Result<Vec<Candidate>, PlatformSkip> {
    if !client_ext
        .split_whitespace()
        .any(|e| e == "EGL_EXT_device_enumeration" || e == "EGL_EXT_device_base")
    {
        return Err(PlatformSkip::NoDeviceEnumeration);
    }
    let function = |function| {
        egl.get_proc_address(function)
            .ok_or(PlatformSkip::MissingFunction { function })
    };
    let query = function("eglQueryDevicesEXT")?;
    let query_string = function("eglQueryDeviceStringEXT")?;
    // SAFETY: the signatures are the ones EGL_EXT_device_enumeration/query define.
    let query: QueryDevices = unsafe { std::mem::transmute(query) };
    let query_string: QueryDeviceString = unsafe { std::mem::transmute(query_string) };

    let mut n: egl::Int = 0;
    // SAFETY: counting call with a null array, as the extension allows.
    if unsafe { query(0, std::ptr::null_mut(), &mut n) } != egl::TRUE {
        return Err(PlatformSkip::DeviceQuery);
    }
    let mut devices = vec![std::ptr::null_mut::<c_void>(); n.max(0) as usize];
    // SAFETY: the array holds `n` slots.
    if unsafe { query(n, devices.as_mut_ptr(), &mut n) } != egl::TRUE {
        return Err(PlatformSkip::DeviceQuery);
    }
    devices.truncate(n.max(0) as usize);

    let string = |dev: *mut c_void, name: egl::Int| -> Option<String> {
        // SAFETY: `dev` came from eglQueryDevicesEXT; a null result means "not offered".
        let p = unsafe { query_string(dev, name) };
        if p.is_null() {
            // Querying an unsupported name sets an EGL error; clear it.
            let _ = egl.get_error();
            None
        } else {
            // SAFETY: EGL returns a NUL-terminated static string.
            Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
        }
    };
    let mut out = Vec::new();
    for dev in devices {
        let ext = string(dev, egl::EXTENSIONS).unwrap_or_default();
        if ext
            .split_whitespace()
            .any(|e| e == "EGL_MESA_device_software")
        {
            continue;
        }
        let has_ext = |name: &str| ext.split_whitespace().any(|e| e == name);
        let name = if has_ext("EGL_EXT_device_query_name") {
            string(dev, RENDERER_EXT)
        } else {
            None
        }
        .or_else(|| {
            if has_ext("EGL_EXT_device_drm") {
                string(dev, DRM_DEVICE_FILE_EXT)
            } else {
                None
            }
        });
        out.push(Candidate {
            platform: Platform {
                name: "device",
                device: name,
            },
            native: dev,
        });
    }
    Ok(out)
}

/// The first config that renders with OpenGL; the error is EGL's last one, `None` where
/// every query succeeded and matched nothing.
fn choose_config(egl: &Egl, display: egl::Display) -> Result<egl::Config, Option<egl::Error>> {
    // Surfaceless Mesa offers GL configs only among pbuffer-capable ones; a driver that
    // has none still works, since no surface is ever made.
    let with_pbuffer = [
        egl::SURFACE_TYPE,
        egl::PBUFFER_BIT,
        egl::RENDERABLE_TYPE,
        egl::OPENGL_BIT,
        egl::NONE,
    ];
    let any = [egl::RENDERABLE_TYPE, egl::OPENGL_BIT, egl::NONE];
    let mut last_err = None;
    for attribs in [&with_pbuffer[..], &any[..]] {
        match egl.choose_first_config(display, attribs) {
            Ok(Some(c)) => return Ok(c),
            Ok(None) => {}
            Err(e) => last_err = Some(e),
        }
    }
    Err(last_err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_say_what_was_found_and_what_was_expected() {
        let none = GpuError::NoPlatform {
            skipped: vec![
                PlatformSkip::MissingFunction {
                    function: "eglQueryDevicesEXT",
                },
                PlatformSkip::NoSurfacelessExtension,
            ],
        };
        assert_eq!(
            none.to_string(),
            "no usable EGL platform/display: device platform: no eglQueryDevicesEXT; \
             EGL_MESA_platform_surfaceless not offered"
        );
        let gl = GpuError::Gl {
            code: glow::INVALID_VALUE,
            during: "drawing 3 glyphs".into(),
        };
        assert_eq!(
            gl.to_string(),
            "GL error GL_INVALID_VALUE (0x0501) drawing 3 glyphs"
        );
        let level = GpuError::TessGenLevel {
            max_level: 32,
            renderer: "llvmpipe".into(),
        };
        assert!(
            level.to_string().contains("is 32 (< 64) on llvmpipe"),
            "{level}"
        );
        let device = Platform {
            name: "device",
            device: Some("/dev/dri/renderD128".into()),
        };
        let config = GpuError::NoConfig {
            platform: device,
            error: None,
        };
        assert_eq!(
            config.to_string(),
            "no EGL config with OpenGL support on the device (/dev/dri/renderD128) platform: \
             no matching config"
        );
    }
}
