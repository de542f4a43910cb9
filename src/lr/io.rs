//! LRSplines' `.lr` text format (`# LRSPLINE SURFACE`).
//!
//! ```text
//! # LRSPLINE SURFACE
//! #    p1    p2    Nbasis    Nline    Nel    dim    rat
//!     3    3    9    8    4    1    0
//! # Basis functions:
//! 0: [0 0 0 1 ] x [0 0 0 1 ] 0.5 (1)          id: [knots u] x [knots v] coef.. (weight)
//! # Mesh lines:
//! 0 x [0, 2] (3)                              constant u: u x [v0, v1] (multiplicity)
//! [0, 2] x 0 (3)                              constant v: [u0, u1] x v (multiplicity)
//! # Elements:
//! 0 [2] : (0, 0) x (1, 1)    {0, 1, 3, 4}     id [2] : (umin, vmin) x (umax, vmax) {support}
//! ```
//!
//! The reader accepts LRSplines' whitespace freedom (it reads tokens, not lines) and
//! comment lines between sections; every error carries the 1-based line it was found
//! on. Declared counts are never trusted for allocation, so a file claiming 10^18
//! functions costs only what it actually contains. The writer prints the shortest
//! decimal that reads back to the same `f64`, so writing what was read is lossless and,
//! for files dunetess wrote, byte-identical.

use std::fmt::Write as _;

use super::basis::BasisFunction;
use super::knots::{Dir, EndMultiplicity, MeshLine, canon, check_end_multiplicity};
use super::surface::{LrSurface, MAX_ORDER};

/// Largest dimension accepted, to bound the work per record on hostile input.
pub const MAX_DIM: usize = 64;

/// What is wrong with a `.lr` file, and on which line (1-based).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReadError {
    /// The file ends before the declared content.
    #[error("line {line}: unexpected end of file")]
    Truncated {
        /// Last line of the file.
        line: usize,
    },
    /// A token other than the one the layout requires.
    #[error("line {line}: expected {expected}, found `{found}`")]
    Unexpected {
        /// Where.
        line: usize,
        /// What the layout requires there.
        expected: &'static str,
        /// What was there.
        found: String,
    },
    /// A NaN or infinite number.
    #[error("line {line}: number is not finite")]
    NonFinite {
        /// Where.
        line: usize,
    },
    /// The file describes an LR volume (or another non-surface object).
    #[error("line {line}: not an LR surface (`{found}`)")]
    NotSurface {
        /// Where.
        line: usize,
        /// The header found.
        found: String,
    },
    /// An order, dimension or count out of the supported range.
    #[error("line {line}: {what} out of range")]
    OutOfRange {
        /// Where.
        line: usize,
        /// Which field.
        what: &'static str,
    },
    /// A local knot vector that decreases.
    #[error("line {line}: knots are not non-decreasing")]
    KnotOrder {
        /// Where.
        line: usize,
    },
    /// A local knot vector with more than `order` equal knots at an end, which makes
    /// the function's support zero-width.
    #[error("line {line}: basis function {function}, knot vector in {dir}: {excess}")]
    KnotMultiplicity {
        /// Where.
        line: usize,
        /// The function's id as written in the file.
        function: i64,
        /// Which of its two knot vectors.
        dir: Dir,
        /// Which end, how many equal knots, and how many the order allows.
        excess: EndMultiplicity,
    },
    /// An element or mesh line with empty or inverted extent.
    #[error("line {line}: empty or inverted interval")]
    Interval {
        /// Where.
        line: usize,
    },
    /// A support id that is not a basis function of the file.
    #[error("line {line}: support id {id} out of range")]
    SupportId {
        /// Where.
        line: usize,
        /// The id.
        id: i64,
    },
    /// An element's support list disagrees with the basis functions' supports.
    #[error("line {line}: element support does not match the basis functions")]
    SupportMismatch {
        /// Where.
        line: usize,
    },
    /// Two basis functions with the same knots.
    #[error("line {line}: duplicate basis function")]
    DuplicateFunction {
        /// Where.
        line: usize,
    },
    /// Content after the last declared element.
    #[error("line {line}: unexpected content after the last element")]
    Trailing {
        /// Where.
        line: usize,
    },
}

struct Tokens<'a> {
    src: &'a [u8],
    pos: usize,
    line: usize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Tok<'a> {
    Punct(u8),
    Word(&'a str),
}

impl<'a> Tokens<'a> {
    /// Skips whitespace and, where `comments`, whole lines starting with `#`.
    fn skip(&mut self, comments: bool) {
        loop {
            while self.pos < self.src.len() && self.src[self.pos].is_ascii_whitespace() {
                if self.src[self.pos] == b'\n' {
                    self.line += 1;
                }
                self.pos += 1;
            }
            if comments && self.pos < self.src.len() && self.src[self.pos] == b'#' {
                while self.pos < self.src.len() && self.src[self.pos] != b'\n' {
                    self.pos += 1;
                }
                continue;
            }
            return;
        }
    }

    fn next(&mut self) -> Result<(Tok<'a>, usize), ReadError> {
        self.skip(false);
        let line = self.line;
        let Some(&c) = self.src.get(self.pos) else {
            return Err(ReadError::Truncated { line });
        };
        if b":[]x(),{}#".contains(&c) {
            self.pos += 1;
            return Ok((Tok::Punct(c), line));
        }
        let start = self.pos;
        while self.pos < self.src.len() {
            let c = self.src[self.pos];
            if c.is_ascii_whitespace()
                || b":[](),{}#".contains(&c)
                || (c == b'x' && self.pos > start)
            {
                break;
            }
            self.pos += 1;
        }
        let w = std::str::from_utf8(&self.src[start..self.pos]).unwrap_or("\u{fffd}");
        Ok((Tok::Word(w), line))
    }

    fn punct(&mut self, p: u8, expected: &'static str) -> Result<usize, ReadError> {
        match self.next()? {
            (Tok::Punct(c), line) if c == p => Ok(line),
            (t, line) => Err(unexpected(t, line, expected)),
        }
    }

    fn number(&mut self) -> Result<(f64, usize), ReadError> {
        match self.next()? {
            (Tok::Word(w), line) => match w.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok((x, line)),
                Ok(_) => Err(ReadError::NonFinite { line }),
                Err(_) => Err(unexpected(Tok::Word(w), line, "a number")),
            },
            (t, line) => Err(unexpected(t, line, "a number")),
        }
    }

    fn integer(&mut self, what: &'static str) -> Result<(i64, usize), ReadError> {
        match self.next()? {
            (Tok::Word(w), line) => w
                .parse::<i64>()
                .map(|x| (x, line))
                .map_err(|_| unexpected(Tok::Word(w), line, what)),
            (t, line) => Err(unexpected(t, line, what)),
        }
    }

    fn count(&mut self, what: &'static str, max: i64) -> Result<usize, ReadError> {
        let (x, line) = self.integer(what)?;
        if x < 0 || x > max {
            return Err(ReadError::OutOfRange { line, what });
        }
        Ok(x as usize)
    }
}

fn unexpected(t: Tok<'_>, line: usize, expected: &'static str) -> ReadError {
    let found = match t {
        Tok::Punct(c) => (c as char).to_string(),
        Tok::Word(w) => w.chars().take(40).collect(),
    };
    ReadError::Unexpected {
        line,
        expected,
        found,
    }
}

/// Reads one LR surface from `.lr` text.
pub fn read(text: &str) -> Result<LrSurface, ReadError> {
    let mut t = Tokens {
        src: text.as_bytes(),
        pos: 0,
        line: 1,
    };
    // The header: `# LRSPLINE SURFACE` (any other `# LRSPLINE` object is refused);
    // other comment lines are skipped as LRSplines does.
    loop {
        t.skip(false);
        if t.src.get(t.pos) != Some(&b'#') {
            break;
        }
        let end = t.src[t.pos..]
            .iter()
            .position(|&c| c == b'\n')
            .map_or(t.src.len(), |n| t.pos + n);
        let head = String::from_utf8_lossy(&t.src[t.pos..end]).to_string();
        let words: Vec<&str> = head.trim_start_matches('#').split_whitespace().collect();
        if words.first() == Some(&"LRSPLINE") && words.get(1) != Some(&"SURFACE") {
            return Err(ReadError::NotSurface {
                line: t.line,
                found: head.trim().chars().take(40).collect(),
            });
        }
        t.pos = end;
    }
    let max_order = MAX_ORDER as i64;
    let p1 = t.count("order p1", max_order)?;
    let p2 = t.count("order p2", max_order)?;
    let nb = t.count("Nbasis", i64::MAX)?;
    let nl = t.count("Nline", i64::MAX)?;
    let ne = t.count("Nel", i64::MAX)?;
    let (dim_raw, dline) = t.integer("dim")?;
    let (rat, rline) = t.integer("rat")?;
    if p1 < 2 || p2 < 2 {
        return Err(ReadError::OutOfRange {
            line: dline,
            what: "order",
        });
    }
    if !(1..=MAX_DIM as i64).contains(&dim_raw) {
        return Err(ReadError::OutOfRange {
            line: dline,
            what: "dim",
        });
    }
    if !(0..=1).contains(&rat) {
        return Err(ReadError::OutOfRange {
            line: rline,
            what: "rat",
        });
    }
    let dim = dim_raw as usize;
    let order = [p1, p2];

    // Capacity from what the text can hold at most, never from the declared counts.
    let cap = |n: usize, min_bytes: usize| n.min(text.len() / min_bytes + 1);
    let mut funcs: Vec<(BasisFunction, usize)> = Vec::with_capacity(cap(nb, 16));
    t.skip(true);
    for _ in 0..nb {
        let (function, line) = t.integer("a basis function id")?;
        t.punct(b':', "`:`")?;
        let mut kn = [Vec::new(), Vec::new()];
        for (d, k) in kn.iter_mut().enumerate() {
            if d == 1 {
                t.punct(b'x', "`x`")?;
            }
            t.punct(b'[', "`[`")?;
            for _ in 0..=order[d] {
                k.push(canon(t.number()?.0));
            }
            t.punct(b']', "`]`")?;
            if k.windows(2).any(|w| w[0] > w[1]) {
                return Err(ReadError::KnotOrder { line });
            }
            check_end_multiplicity(k, order[d]).map_err(|excess| ReadError::KnotMultiplicity {
                line,
                function,
                dir: if d == 0 { Dir::U } else { Dir::V },
                excess,
            })?;
        }
        let mut coef = Vec::with_capacity(dim);
        for _ in 0..dim {
            coef.push(t.number()?.0);
        }
        t.punct(b'(', "`(`")?;
        let (weight, wl) = t.number()?;
        if weight <= 0.0 {
            return Err(ReadError::OutOfRange {
                line: wl,
                what: "weight",
            });
        }
        t.punct(b')', "`)`")?;
        let [knots_u, knots_v] = kn;
        funcs.push((
            BasisFunction {
                knots_u,
                knots_v,
                weight,
                coef,
            },
            line,
        ));
    }
    t.skip(true);
    let mut lines = Vec::with_capacity(cap(nl, 12));
    for _ in 0..nl {
        t.skip(false);
        let line = t.line;
        let ml = if t.src.get(t.pos) == Some(&b'[') {
            t.punct(b'[', "`[`")?;
            let a = t.number()?.0;
            t.punct(b',', "`,`")?;
            let b = t.number()?.0;
            t.punct(b']', "`]`")?;
            t.punct(b'x', "`x`")?;
            let v = t.number()?.0;
            (Dir::V, v, a, b)
        } else {
            let u = t.number()?.0;
            t.punct(b'x', "`x`")?;
            t.punct(b'[', "`[`")?;
            let a = t.number()?.0;
            t.punct(b',', "`,`")?;
            let b = t.number()?.0;
            t.punct(b']', "`]`")?;
            (Dir::U, u, a, b)
        };
        t.punct(b'(', "`(`")?;
        let m = t.count("multiplicity", 1 << 20)?;
        t.punct(b')', "`)`")?;
        let (dir, value, start, stop) = ml;
        if start >= stop {
            return Err(ReadError::Interval { line });
        }
        if m == 0 || m > order[dir.index()] {
            return Err(ReadError::OutOfRange {
                line,
                what: "multiplicity",
            });
        }
        lines.push(MeshLine {
            const_dir: dir,
            value: canon(value),
            start: canon(start),
            stop: canon(stop),
            multiplicity: m as u32,
        });
    }
    t.skip(true);
    let mut elems: Vec<([f64; 4], Vec<u32>, usize)> = Vec::with_capacity(cap(ne, 24));
    for _ in 0..ne {
        let (_, line) = t.integer("an element id")?;
        t.punct(b'[', "`[`")?;
        let (d, dl) = t.integer("the element dimension")?;
        if d != 2 {
            return Err(ReadError::NotSurface {
                line: dl,
                found: format!("element of dimension {d}"),
            });
        }
        t.punct(b']', "`]`")?;
        t.punct(b':', "`:`")?;
        let mut r = [0.0; 4];
        for (k, close) in [(0usize, b'x'), (1, b'{')] {
            t.punct(b'(', "`(`")?;
            r[k] = canon(t.number()?.0);
            t.punct(b',', "`,`")?;
            r[k + 2] = canon(t.number()?.0);
            t.punct(b')', "`)`")?;
            t.punct(close, if close == b'x' { "`x`" } else { "`{`" })?;
        }
        let r = [r[0], r[1], r[2], r[3]];
        if r[0] >= r[1] || r[2] >= r[3] {
            return Err(ReadError::Interval { line });
        }
        let mut sup = Vec::new();
        loop {
            let (id, il) = t.integer("a support id")?;
            if id < 0 || id as usize >= funcs.len() {
                return Err(ReadError::SupportId { line: il, id });
            }
            sup.push(id as u32);
            match t.next()? {
                (Tok::Punct(b','), _) => continue,
                (Tok::Punct(b'}'), _) => break,
                (tok, l) => return Err(unexpected(tok, l, "`,` or `}`")),
            }
        }
        elems.push((r, sup, line));
    }
    t.skip(true);
    if t.pos < t.src.len() {
        return Err(ReadError::Trailing { line: t.line });
    }
    let last = t.line;
    if elems.is_empty() || funcs.is_empty() {
        return Err(ReadError::Truncated { line: last });
    }
    let mut domain = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for (r, _, _) in &elems {
        domain = [
            domain[0].min(r[0]),
            domain[1].max(r[1]),
            domain[2].min(r[2]),
            domain[3].max(r[3]),
        ];
    }
    let mut s = LrSurface::empty(order, dim, rat == 1, domain);
    for (f, line) in funcs {
        let sup = f.support();
        if sup[0] < domain[0] || sup[1] > domain[1] || sup[2] < domain[2] || sup[3] > domain[3] {
            return Err(ReadError::Interval { line });
        }
        let before = s.num_basis();
        s.add_function(f);
        if s.num_basis() == before {
            return Err(ReadError::DuplicateFunction { line });
        }
    }
    for l in lines {
        s.push_line(l);
    }
    for (r, _, _) in &elems {
        s.push_element(*r);
    }
    s.refresh_supports();
    for (e, (_, mut sup, line)) in elems.into_iter().enumerate() {
        sup.sort_unstable();
        sup.dedup();
        if s.elements[e].support != sup {
            return Err(ReadError::SupportMismatch { line });
        }
    }
    s.gap_points.clear();
    s.gap_elements.clear();
    Ok(s)
}

/// The shortest decimal that reads back to `x`; exponent form only for very large or
/// small magnitudes, as C++ streams would print them.
fn num(out: &mut String, x: f64) {
    let a = x.abs();
    if a != 0.0 && !(1e-5..1e16).contains(&a) {
        let _ = write!(out, "{x:e}");
    } else {
        let _ = write!(out, "{x}");
    }
}

/// Writes the surface in LRSplines' layout. Basis functions are numbered `0..n` in id
/// order; elements and mesh lines keep the surface's order.
#[must_use]
pub fn write(s: &LrSurface) -> String {
    let map = s.compact_ids();
    let lines = s.lines();
    let mut o = String::new();
    let _ = writeln!(o, "# LRSPLINE SURFACE");
    let _ = writeln!(o, "#\tp1\tp2\tNbasis\tNline\tNel\tdim\trat");
    let _ = writeln!(
        o,
        "\t{}\t{}\t{}\t{}\t{}\t{}\t{}",
        s.order[0],
        s.order[1],
        s.num_basis(),
        lines.len(),
        s.num_elements(),
        s.dim,
        u8::from(s.rational)
    );
    let _ = writeln!(o, "# Basis functions:");
    for (id, b) in s.basis() {
        let _ = write!(o, "{}: [", map[id as usize]);
        for &k in &b.knots_u {
            num(&mut o, k);
            o.push(' ');
        }
        o.push_str("] x [");
        for &k in &b.knots_v {
            num(&mut o, k);
            o.push(' ');
        }
        o.push(']');
        for &c in &b.coef {
            o.push(' ');
            num(&mut o, c);
        }
        o.push_str(" (");
        num(&mut o, b.weight);
        o.push_str(")\n");
    }
    let _ = writeln!(o, "# Mesh lines:");
    for l in &lines {
        let mut a = String::new();
        let mut b = String::new();
        let mut v = String::new();
        num(&mut a, l.start);
        num(&mut b, l.stop);
        num(&mut v, l.value);
        let _ = match l.const_dir {
            Dir::U => writeln!(o, "{v} x [{a}, {b}] ({})", l.multiplicity),
            Dir::V => writeln!(o, "[{a}, {b}] x {v} ({})", l.multiplicity),
        };
    }
    let _ = writeln!(o, "# Elements:");
    for (i, e) in s.elements().iter().enumerate() {
        let mut r = [String::new(), String::new(), String::new(), String::new()];
        for (k, x) in e.rect.iter().enumerate() {
            num(&mut r[k], *x);
        }
        let _ = write!(
            o,
            "{i} [2] : ({}, {}) x ({}, {})    {{",
            r[0], r[2], r[1], r[3]
        );
        let mut ids: Vec<u32> = e.support.iter().map(|&b| map[b as usize]).collect();
        ids.sort_unstable();
        for (k, id) in ids.iter().enumerate() {
            if k > 0 {
                o.push_str(", ");
            }
            let _ = write!(o, "{id}");
        }
        o.push_str("}\n");
    }
    o
}
