//! A page's request for a view, read from its query string and checked: which scene,
//! the camera, the frame's size, the settings changed and the layers hidden. A view is
//! turned into scene-file text, the same text "save view" downloads, so a frame is
//! always the picture of a scene file that `dunetess render` reads.
//!
//! Every refusal says which parameter and what was expected; the server answers it with
//! a 400.

use std::path::Path;

use super::catalog::Entry;
use super::settings::{self, LAYERS};

/// The largest side of a frame, in pixels.
pub const MAX_SIDE: u32 = 4096;
/// The most pixels of a frame (4096 x 2304): with the depth and id planes, about 110 MB.
pub const MAX_PIXELS: u64 = 4096 * 2304;
/// How many times smaller each way a preview is than the frame it stands for: 2 up to
/// a megapixel, 3 up to 2.4 (1920 x 1080 previews at 640 x 360), 4 above. A preview's
/// time follows its pixels, and a drag's frames must keep coming at any window size.
#[must_use]
pub fn preview_factor(width: u32, height: u32) -> u32 {
    match u64::from(width) * u64::from(height) {
        0..=1_000_000 => 2,
        1_000_001..=2_400_000 => 3,
        _ => 4,
    }
}

/// Which path draws a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RenderPath {
    /// The CPU oracle.
    Cpu,
    /// The GLSL twins through OpenGL.
    Gpu,
}

/// A checked request.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewQuery {
    /// The scene's name in the catalog.
    pub scene: String,
    /// The frame's size, or the scene's.
    pub size: Option<[u32; 2]>,
    /// `[camera]` keys replaced: eye, target, up, fov_y, height, near, far.
    pub camera: Vec<(&'static str, toml::Value)>,
    /// Settings changed, as (layer, key, value).
    pub sets: Vec<(String, String, toml::Value)>,
    /// Layers left out.
    pub hide: Vec<&'static str>,
    /// A reduced frame while the view moves.
    pub preview: bool,
    /// Who asks (a page's own id), for dropping requests a newer one has overtaken.
    pub client: Option<String>,
    /// The request's number within its client.
    pub seq: u64,
    /// Which path draws.
    pub path: RenderPath,
    /// A pixel (column, row from the top) for a pick.
    pub pixel: Option<[u32; 2]>,
}

/// Why a request was refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{param}: {reason}")]
pub struct BadRequest {
    /// The parameter.
    pub param: String,
    /// What is wrong with it.
    pub reason: String,
}

fn bad(param: &str, reason: impl Into<String>) -> BadRequest {
    BadRequest {
        param: param.to_string(),
        reason: reason.into(),
    }
}

fn finite(param: &str, s: &str) -> Result<f64, BadRequest> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| bad(param, format!("expected a finite number, got {s:?}")))
}

fn point(param: &str, s: &str) -> Result<toml::Value, BadRequest> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(bad(param, format!("expected x,y,z, got {s:?}")));
    }
    let v = parts
        .iter()
        .map(|p| finite(param, p).map(toml::Value::Float))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(toml::Value::Array(v))
}

fn whole(param: &str, s: &str) -> Result<u64, BadRequest> {
    s.trim()
        .parse::<u64>()
        .map_err(|_| bad(param, format!("expected a whole number, got {s:?}")))
}

impl ViewQuery {
    /// Reads the query's pairs; an unknown parameter is refused.
    pub fn parse(pairs: &[(String, String)]) -> Result<ViewQuery, BadRequest> {
        let mut q = ViewQuery {
            scene: String::new(),
            size: None,
            camera: Vec::new(),
            sets: Vec::new(),
            hide: Vec::new(),
            preview: false,
            client: None,
            seq: 0,
            path: RenderPath::Cpu,
            pixel: None,
        };
        let (mut w, mut h, mut x, mut y) = (None, None, None, None);
        for (k, v) in pairs {
            match k.as_str() {
                "scene" => q.scene = v.clone(),
                "w" => w = Some(whole(k, v)?),
                "h" => h = Some(whole(k, v)?),
                "x" => x = Some(whole(k, v)?),
                "y" => y = Some(whole(k, v)?),
                "eye" => q.camera.push(("eye", point(k, v)?)),
                "target" => q.camera.push(("target", point(k, v)?)),
                "up" => q.camera.push(("up", point(k, v)?)),
                "fov_y" => q.camera.push(("fov_y", toml::Value::Float(finite(k, v)?))),
                "height" => q.camera.push(("height", toml::Value::Float(finite(k, v)?))),
                "near" => q.camera.push(("near", toml::Value::Float(finite(k, v)?))),
                "far" => q.camera.push(("far", toml::Value::Float(finite(k, v)?))),
                "set" => q.sets.push(parse_set(v)?),
                "hide" => {
                    for layer in v.split(',').filter(|l| !l.is_empty()) {
                        let known = LAYERS.iter().find(|&&l| l == layer).ok_or_else(|| {
                            bad(k, format!("unknown layer {layer:?}: expected {LAYERS:?}"))
                        })?;
                        q.hide.push(known);
                    }
                }
                "preview" => {
                    q.preview = match v.as_str() {
                        "0" | "false" => false,
                        "1" | "true" => true,
                        _ => return Err(bad(k, format!("expected 0 or 1, got {v:?}"))),
                    }
                }
                "client" => {
                    if v.len() > 64 {
                        return Err(bad(k, "expected at most 64 characters"));
                    }
                    q.client = Some(v.clone());
                }
                "seq" => q.seq = whole(k, v)?,
                "path" => {
                    q.path = match v.as_str() {
                        "cpu" => RenderPath::Cpu,
                        "gpu" => RenderPath::Gpu,
                        _ => return Err(bad(k, format!("expected cpu or gpu, got {v:?}"))),
                    }
                }
                _ => return Err(bad(k, "unknown parameter")),
            }
        }
        if q.scene.is_empty() {
            return Err(bad(
                "scene",
                "missing: the name of one of the viewer's scenes",
            ));
        }
        q.size = match (w, h) {
            (None, None) => None,
            (Some(w), Some(h)) => {
                let side = |p: &str, v: u64| {
                    if (1..=u64::from(MAX_SIDE)).contains(&v) {
                        Ok(v as u32)
                    } else {
                        Err(bad(p, format!("expected 1 to {MAX_SIDE} pixels, got {v}")))
                    }
                };
                let (w, h) = (side("w", w)?, side("h", h)?);
                if u64::from(w) * u64::from(h) > MAX_PIXELS {
                    return Err(bad(
                        "w",
                        format!("{w}x{h} is more than {MAX_PIXELS} pixels"),
                    ));
                }
                Some([w, h])
            }
            _ => return Err(bad("w", "give both w and h, or neither")),
        };
        q.pixel = match (x, y) {
            (None, None) => None,
            (Some(x), Some(y)) => Some([
                u32::try_from(x).map_err(|_| bad("x", "too large"))?,
                u32::try_from(y).map_err(|_| bad("y", "too large"))?,
            ]),
            _ => return Err(bad("x", "give both x and y")),
        };
        Ok(q)
    }

    /// The same view's full frame: this request without `preview`.
    #[must_use]
    pub fn full(&self) -> ViewQuery {
        ViewQuery {
            preview: false,
            ..self.clone()
        }
    }

    /// The scene-file table of this view of `entry`: the file's table with the camera,
    /// the size and the settings replaced and the hidden layers left out; a preview is
    /// smaller and its pixel-measured settings scaled with it.
    pub fn table(&self, entry: &Entry) -> Result<toml::Table, BadRequest> {
        let mut t = entry.table.clone();
        let sub = |t: &mut toml::Table, name: &str| -> toml::Table {
            t.remove(name)
                .and_then(|v| v.as_table().cloned())
                .unwrap_or_default()
        };
        let mut camera = sub(&mut t, "camera");
        for (k, v) in &self.camera {
            camera.insert((*k).to_string(), v.clone());
        }
        t.insert("camera".into(), camera.into());
        let mut image = sub(&mut t, "image");
        let [mut w, mut h] = self
            .size
            .unwrap_or([entry.scene.image.width, entry.scene.image.height]);
        let factor = if self.preview {
            preview_factor(w, h)
        } else {
            1
        };
        w = w.div_ceil(factor);
        h = h.div_ceil(factor);
        image.insert("width".into(), i64::from(w).into());
        image.insert("height".into(), i64::from(h).into());
        t.insert("image".into(), image.into());
        for (layer, key, value) in &self.sets {
            let Some(table) = t.get_mut(layer).and_then(toml::Value::as_table_mut) else {
                return Err(bad(
                    "set",
                    format!("{layer}.{key}: scene {:?} has no [{layer}]", entry.name),
                ));
            };
            table.insert(key.clone(), value.clone());
        }
        if self.preview {
            for (layer, key, default, min) in settings::pixel_keys() {
                if let Some(table) = t.get_mut(layer).and_then(toml::Value::as_table_mut) {
                    let v = table
                        .get(key)
                        .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
                        .unwrap_or(default);
                    let scaled = (v / f64::from(factor)).max(min);
                    table.insert(key.into(), scaled.into());
                }
            }
        }
        for layer in &self.hide {
            t.remove(*layer);
            // The points are measured against the surface: they go with it.
            if *layer == "surface" {
                t.remove("points");
            }
        }
        Ok(t)
    }
}

/// `LAYER.KEY=VALUE`, with VALUE a TOML value and the key one a page may set.
fn parse_set(s: &str) -> Result<(String, String, toml::Value), BadRequest> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| bad("set", format!("expected LAYER.KEY=VALUE, got {s:?}")))?;
    let (layer, key) = name
        .split_once('.')
        .ok_or_else(|| bad("set", format!("expected LAYER.KEY=VALUE, got {s:?}")))?;
    if !settings::allowed(layer, key) {
        return Err(bad(
            "set",
            format!("{layer}.{key}: not a setting a page may change"),
        ));
    }
    let mut doc: toml::Table = format!("v = {value}").parse().map_err(|_| {
        bad(
            "set",
            format!("{layer}.{key}: {value:?} is not a TOML value"),
        )
    })?;
    let v = doc
        .remove("v")
        .ok_or_else(|| bad("set", format!("{layer}.{key}: no value")))?;
    if let Some(f) = v.as_float()
        && !f.is_finite()
    {
        return Err(bad(
            "set",
            format!("{layer}.{key}: expected a finite number"),
        ));
    }
    Ok((layer.to_string(), key.to_string(), v))
}

/// The text of a scene table, with a header saying where it came from.
#[must_use]
pub fn scene_text(table: &toml::Table, header: &str) -> String {
    let body = toml::to_string(table).unwrap_or_default();
    let comments: String = header.lines().map(|l| format!("# {l}\n")).collect();
    format!("{comments}\n{body}")
}

/// `table` with the files its layers read made absolute against `dir`, so that the
/// saved view reads the same data wherever it is put.
#[must_use]
pub fn absolute_files(mut table: toml::Table, dir: &Path) -> toml::Table {
    let abs = |v: &mut toml::Value| {
        if let Some(s) = v.as_str() {
            *v = toml::Value::String(dir.join(s).display().to_string());
        }
    };
    if let Some(s) = table.get_mut("surface").and_then(toml::Value::as_table_mut) {
        if let Some(v) = s.get_mut("lr") {
            abs(v);
        }
        match s.get_mut("tiles") {
            Some(toml::Value::Array(a)) => a.iter_mut().for_each(abs),
            Some(v) => abs(v),
            None => {}
        }
    }
    if let Some(v) = table
        .get_mut("points")
        .and_then(toml::Value::as_table_mut)
        .and_then(|p| p.get_mut("file"))
    {
        abs(v);
    }
    if let Some(v) = table
        .get_mut("glyphs")
        .and_then(toml::Value::as_table_mut)
        .and_then(|g| g.get_mut("field"))
        .and_then(toml::Value::as_table_mut)
        .and_then(|f| f.get_mut("exr"))
    {
        abs(v);
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pairs(s: &[(&str, &str)]) -> Vec<(String, String)> {
        s.iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect()
    }

    #[test]
    fn refusals_name_the_parameter() {
        let cases: [(&[(&str, &str)], &str); 9] = [
            (&[], "scene"),
            (&[("scene", "a"), ("eye", "NaN,0,0")], "eye"),
            (&[("scene", "a"), ("eye", "1,2")], "eye"),
            (&[("scene", "a"), ("w", "100000"), ("h", "10")], "w"),
            (&[("scene", "a"), ("w", "4096"), ("h", "4096")], "w"),
            (&[("scene", "a"), ("w", "10")], "w"),
            (
                &[("scene", "a"), ("set", "surface.lr=\"/etc/passwd\"")],
                "set",
            ),
            (
                &[("scene", "a"), ("set", "surface.tolerance_px=inf")],
                "set",
            ),
            (&[("scene", "a"), ("bogus", "1")], "bogus"),
        ];
        for (q, param) in cases {
            let e = ViewQuery::parse(&pairs(q)).unwrap_err();
            assert_eq!(e.param, param, "{q:?}: {e}");
        }
    }

    #[test]
    fn previews_are_smaller_the_larger_the_frame() {
        assert_eq!(preview_factor(960, 540), 2);
        assert_eq!(preview_factor(1000, 1000), 2);
        assert_eq!(preview_factor(1920, 1080), 3);
        assert_eq!(preview_factor(3840, 2160), 4);
    }

    #[test]
    fn a_setting_is_a_toml_value() {
        let q = ViewQuery::parse(&pairs(&[
            ("scene", "a"),
            ("set", "surface.overlay=[\"elements\"]"),
            ("set", "glyphs.color_source={ channel = \"correlation\" }"),
        ]))
        .unwrap();
        assert_eq!(q.sets[0].2.as_array().unwrap().len(), 1);
        assert!(q.sets[1].2.as_table().unwrap().contains_key("channel"));
    }
}
