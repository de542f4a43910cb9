//! Local refinement: inserting mesh line segments, and the strategies that choose them.
//!
//! Inserting a line splits, by knot insertion, every basis function whose support it
//! crosses completely, repeatedly, until no function is crossed by a line whose knot
//! it lacks; children equal to an existing function are merged (their weighted
//! coefficients add). Elements the line crosses are split. Everything is found through
//! the spatial indexes, so one insertion touches only the neighbourhood of the line.
//!
//! The strategies and the a-posteriori gap closing follow LRSplines'
//! `refineElement`/`refineBasisFunction`/`refineByDimensionIncrease` semantics (full
//! span, minimum span, structured mesh; Johannessen, Kvamsdal, Dokken 2014), so the same
//! sequence of calls gives the same mesh in both libraries.

use super::basis::BasisFunction;
use super::element::contains_rect;
use super::knots::{Dir, MeshLine, canon, midpoint};
use super::split::Piece;
use super::surface::{Before, LrSurface};

/// How refinement chooses lines (Johannessen et al. 2014).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Strategy {
    /// Split every function supported on the element: lines span the union of their supports.
    #[default]
    FullSpan,
    /// Split at least one function: lines span the smallest supported function.
    MinSpan,
    /// Halve the largest knot intervals of a function (a function-based strategy; given
    /// elements it behaves as full span, as LRSplines does).
    Structured,
}

/// Refinement settings; the defaults are LRSplines'.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefineOptions {
    /// Line choice.
    pub strategy: Strategy,
    /// Multiplicity of inserted lines.
    pub multiplicity: u32,
    /// An element at least this many times wider than tall is only split across its
    /// width (and the other way round).
    pub max_aspect_ratio: f64,
    /// Close gaps between collinear line ends across an element after refining.
    pub close_gaps: bool,
}

impl Default for RefineOptions {
    fn default() -> Self {
        RefineOptions {
            strategy: Strategy::FullSpan,
            multiplicity: 1,
            max_aspect_ratio: 2.0,
            close_gaps: true,
        }
    }
}

/// Why a refinement was refused. The surface is unchanged when one is returned before
/// any line was inserted (all argument checks happen first).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RefineError {
    /// An element index past the end.
    #[error("element {0} does not exist")]
    NoSuchElement(usize),
    /// A basis function id that is not live.
    #[error("basis function {0} does not exist")]
    NoSuchFunction(u32),
    /// A line that is not finite, has `start >= stop`, leaves the domain, or has
    /// multiplicity 0 or above the order.
    #[error("invalid mesh line {0:?}")]
    InvalidLine(MeshLine),
    /// The midpoint of an interval is not representable strictly inside it.
    #[error("interval [{0}, {1}] is too small to halve in f64")]
    NoRoomForKnot(f64, f64),
    /// An error vector whose length is not the number of elements.
    #[error("expected {expected} element errors, got {got}")]
    ErrorCount {
        /// Number of elements.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A growth factor that is not finite and positive, or an error that is NaN.
    #[error("invalid growth factor or error value")]
    InvalidValue,
}

fn mid(a: f64, b: f64) -> Result<f64, RefineError> {
    midpoint(a, b).ok_or(RefineError::NoRoomForKnot(a, b))
}

impl LrSurface {
    /// Inserts one mesh line segment (merging it with collinear overlapping lines) and
    /// splits what it crosses. No gap closing: that is a strategy-level fix.
    pub fn insert_line(&mut self, line: MeshLine) -> Result<(), RefineError> {
        self.check_line(&line)?;
        self.insert_line_unchecked(line);
        self.refresh_supports();
        Ok(())
    }

    /// The surface on the rectangle `rect` (inside the domain) alone, as a surface of its
    /// own: lines of full multiplicity along `rect`'s edges cut every function that
    /// crosses them (knot insertion, so the surface is unchanged), and the functions,
    /// lines and elements inside `rect` are kept. On `rect` the result is this surface.
    /// This is how a tile fitted past its square is cut back to it.
    pub fn restricted(&self, rect: [f64; 4]) -> Result<LrSurface, RefineError> {
        let d = self.domain;
        let inside = d[0] <= rect[0] && rect[0] < rect[1] && rect[1] <= d[1];
        let inside = inside && d[2] <= rect[2] && rect[2] < rect[3] && rect[3] <= d[3];
        if !inside {
            return Err(RefineError::InvalidLine(MeshLine::const_u(
                rect[0], rect[2], rect[3], 1,
            )));
        }
        let mut cut = self.clone();
        let [pu, pv] = [self.order[0] as u32, self.order[1] as u32];
        for (x, lo, hi) in [(rect[0], d[0], d[1]), (rect[1], d[0], d[1])] {
            if lo < x && x < hi {
                cut.insert_line(MeshLine::const_u(x, d[2], d[3], pu))?;
            }
        }
        for (y, lo, hi) in [(rect[2], d[2], d[3]), (rect[3], d[2], d[3])] {
            if lo < y && y < hi {
                cut.insert_line(MeshLine::const_v(y, d[0], d[1], pv))?;
            }
        }
        let mut s = LrSurface::empty(self.order, self.dim, self.rational, rect);
        for (_, f) in cut.basis() {
            if contains_rect(&rect, &f.support()) {
                s.add_function(f.clone());
            }
        }
        for l in cut.lines() {
            let (lo, hi, olo, ohi) = match l.const_dir {
                Dir::U => (rect[0], rect[1], rect[2], rect[3]),
                Dir::V => (rect[2], rect[3], rect[0], rect[1]),
            };
            let (start, stop) = (l.start.max(olo), l.stop.min(ohi));
            if lo <= l.value && l.value <= hi && start < stop {
                s.push_line(MeshLine { start, stop, ..l });
            }
        }
        for e in cut.elements() {
            if contains_rect(&rect, &e.rect) {
                s.push_element(e.rect);
            }
        }
        s.refresh_supports();
        s.gap_points.clear();
        s.gap_elements.clear();
        Ok(s)
    }

    /// One surface from `parts` that tile a rectangle (a stitched tile set, in one
    /// frame): their functions, elements and mesh lines together, collinear lines of one
    /// multiplicity that meet joined into one. Each part's edges keep their full
    /// multiplicity, so the union is, on each part's domain, that part exactly; where the
    /// parts were stitched it is as smooth as the stitch made it. `None` when the parts
    /// differ in order, dimension or rationality, or do not tile their bounding
    /// rectangle (a gap or an overlap).
    #[must_use]
    pub fn union(parts: &[LrSurface]) -> Option<LrSurface> {
        let first = parts.first()?;
        if parts
            .iter()
            .any(|p| p.order != first.order || p.dim != first.dim || p.rational != first.rational)
        {
            return None;
        }
        let mut domain = first.domain;
        for p in parts {
            let d = p.domain;
            domain = [
                domain[0].min(d[0]),
                domain[1].max(d[1]),
                domain[2].min(d[2]),
                domain[3].max(d[3]),
            ];
        }
        // Tiling: no two parts overlap, and their areas add up to the rectangle's.
        for (i, a) in parts.iter().enumerate() {
            if parts[i + 1..]
                .iter()
                .any(|b| super::element::interiors_meet(&a.domain, &b.domain))
            {
                return None;
            }
        }
        let area = |d: [f64; 4]| (d[1] - d[0]) * (d[3] - d[2]);
        let total: f64 = parts.iter().map(|p| area(p.domain)).sum();
        if (total - area(domain)).abs() > 1e-9 * area(domain) {
            return None;
        }
        let mut s = LrSurface::empty(first.order, first.dim, first.rational, domain);
        for p in parts {
            for (_, f) in p.basis() {
                s.add_function(f.clone());
            }
        }
        // Lines by direction, value and multiplicity, joined where they meet.
        let mut lines: Vec<MeshLine> = parts.iter().flat_map(LrSurface::lines).collect();
        lines.sort_by(|a, b| {
            (a.const_dir.index(), a.multiplicity)
                .cmp(&(b.const_dir.index(), b.multiplicity))
                .then(a.value.total_cmp(&b.value))
                .then(a.start.total_cmp(&b.start))
        });
        let mut joined: Vec<MeshLine> = Vec::new();
        for l in lines {
            match joined.last_mut() {
                Some(j)
                    if j.const_dir == l.const_dir
                        && j.multiplicity == l.multiplicity
                        && j.value == l.value
                        && l.start <= j.stop =>
                {
                    j.stop = j.stop.max(l.stop);
                }
                _ => joined.push(l),
            }
        }
        for l in joined {
            s.push_line(l);
        }
        for p in parts {
            for e in p.elements() {
                s.push_element(e.rect);
            }
        }
        s.refresh_supports();
        s.gap_points.clear();
        s.gap_elements.clear();
        Some(s)
    }

    fn check_line(&self, l: &MeshLine) -> Result<(), RefineError> {
        let d = self.domain;
        let (lo, hi, olo, ohi) = match l.const_dir {
            Dir::U => (d[0], d[1], d[2], d[3]),
            Dir::V => (d[2], d[3], d[0], d[1]),
        };
        let order = self.order[l.const_dir.index()] as u32;
        let ok = l.value.is_finite()
            && l.start.is_finite()
            && l.stop.is_finite()
            && l.start < l.stop
            && lo <= l.value
            && l.value <= hi
            && olo <= l.start
            && l.stop <= ohi
            && (1..=order).contains(&l.multiplicity);
        if ok {
            Ok(())
        } else {
            Err(RefineError::InvalidLine(*l))
        }
    }

    pub(crate) fn insert_line_unchecked(&mut self, line: MeshLine) {
        let line = MeshLine {
            value: canon(line.value),
            start: canon(line.start),
            stop: canon(line.stop),
            ..line
        };
        let (start, stop) = (line.start, line.stop);
        let mut new = line;
        let mut ids: Vec<u32> = self
            .line_index
            .at(line.const_dir, line.value)
            .iter()
            .copied()
            .filter(|&i| {
                let m = self.lines[i as usize].expect("indexed");
                m.start <= stop && m.stop >= start
            })
            .collect();
        ids.sort_unstable_by_key(|&i| self.line_seq[i as usize]);
        for i in ids {
            let m = self.lines[i as usize].expect("indexed");
            if m.start <= start && m.stop >= stop {
                if m.multiplicity < new.multiplicity {
                    if m.start == start && m.stop == stop {
                        self.remove_line(i);
                    }
                    // else: a partial raise of multiplicity keeps both lines.
                } else {
                    return; // already there
                }
            } else if m.multiplicity < new.multiplicity {
                let mut m2 = m;
                if m2.start > start {
                    m2.start = new.start;
                }
                if m2.stop < stop {
                    m2.stop = new.stop;
                }
                // Same direction and value: the line index is unchanged.
                self.lines[i as usize] = Some(m2);
                self.note_line_ends(&m2);
            } else {
                if m.start < start {
                    new.start = m.start;
                }
                if m.stop > stop {
                    new.stop = m.stop;
                }
                if m.multiplicity == new.multiplicity {
                    self.remove_line(i);
                }
            }
        }
        self.push_line(new);
        self.note_line_ends(&new);

        // Elements the line cuts, in index order (each keeps its lower half).
        let mut cut: Vec<u32> = Vec::new();
        self.element_index.for_each_meeting(&new.rect(), |e, r| {
            if new.crosses(r) {
                cut.push(e);
            }
        });
        cut.sort_unstable();
        cut.dedup();
        for e in cut {
            self.split_element(e, new.const_dir, new.value);
            self.gap_elements.push(e);
            self.gap_elements.push((self.elements.len() - 1) as u32);
        }

        // Functions the new line crosses, then their children against every line.
        let d = new.const_dir.index();
        let mut hit: Vec<u32> = Vec::new();
        self.basis_index.for_each_meeting(&new.rect(), |b, sup| {
            if new.crosses(sup) {
                let f = self.basis[b as usize].as_ref().expect("indexed");
                if f.multiplicity(d, new.value) < new.multiplicity {
                    hit.push(b);
                }
            }
        });
        hit.sort_unstable();
        hit.dedup();
        // The coefficients of the removed functions, which all their pieces share.
        let mut coefs: Vec<Vec<f64>> = Vec::with_capacity(hit.len());
        let mut queue: Vec<Piece> = Vec::new();
        // The elements under the removed functions are marked once, as the box around
        // all of them: the supports along one line overlap several deep, so marking
        // each would visit most elements several times. Marking more elements than
        // changed costs only their refresh, which gives them the same list.
        let mut region: Option<[f64; 4]> = None;
        for b in hit {
            let f = self.take_function(b);
            let s = f.support();
            region = Some(region.map_or(s, |r| {
                [
                    r[0].min(s[0]),
                    r[1].max(s[1]),
                    r[2].min(s[2]),
                    r[3].max(s[3]),
                ]
            }));
            queue.extend(Piece::of(&f, coefs.len() as u32).split(d, new.value));
            coefs.push(f.coef);
        }
        if let Some(r) = region {
            self.mark_region(&r);
        }
        while let Some(p) = queue.pop() {
            match self.crossing_line(&p) {
                Some((dir, x)) => queue.extend(p.split(dir, x)),
                None => {
                    self.add_piece(&p, &coefs[p.source as usize]);
                }
            }
        }
    }

    /// The first line (by id) that crosses `f`'s support where `f` lacks multiplicity.
    fn crossing_line(&self, f: &Piece) -> Option<(usize, f64)> {
        let s = f.support();
        let mut first: Option<(u32, MeshLine)> = None;
        for (dir, lo, hi) in [(Dir::U, s[0], s[1]), (Dir::V, s[2], s[3])] {
            self.line_index.for_each_between(dir, lo, hi, |i| {
                if first.is_some_and(|(j, _)| j <= i) {
                    return;
                }
                if let Some(m) = self.lines[i as usize]
                    && m.crosses(&s)
                    && f.multiplicity(m.const_dir.index(), m.value) < m.multiplicity
                {
                    first = Some((i, m));
                }
            });
        }
        first.map(|(_, m)| (m.const_dir.index(), m.value))
    }

    fn note_line_ends(&mut self, l: &MeshLine) {
        let (a, b) = match l.const_dir {
            Dir::U => ([l.value, l.start], [l.value, l.stop]),
            Dir::V => ([l.start, l.value], [l.stop, l.value]),
        };
        self.gap_points.push(a);
        self.gap_points.push(b);
    }

    /// The lines a strategy inserts to refine the element `rect` on which `funcs` are
    /// supported (full or minimum span), for orders `order`.
    fn element_lines(
        order: [usize; 2],
        rect: [f64; 4],
        mut funcs: Vec<&BasisFunction>,
        opts: &RefineOptions,
        out: &mut Vec<MeshLine>,
    ) -> Result<(), RefineError> {
        let [eu0, eu1, ev0, ev1] = rect;
        let only_u = (ev1 - ev0) >= opts.max_aspect_ratio * (eu1 - eu0);
        let only_v = (eu1 - eu0) >= opts.max_aspect_ratio * (ev1 - ev0);
        let (mut u0, mut u1, mut v0, mut v1) = (eu0, eu1, ev0, ev1);
        // Ties are broken by visiting order; LRSplines visits by its hash key.
        // The key takes a log2 per knot: computed once per function, not per comparison
        // (both sorts are stable, so the order is the same).
        funcs.sort_by_cached_key(|f| f.lrsplines_order_key());
        if opts.strategy == Strategy::MinSpan {
            // The smallest supported function in each direction; among equals, the one
            // whose knots sit most symmetrically around the element.
            let p = order;
            let (mut best_du, mut best_dv) = (f64::INFINITY, f64::INFINITY);
            let (mut bsu, mut beu, mut bsv, mut bev) = (p[0] + 2, p[0] + 2, p[1] + 2, p[1] + 2);
            for f in funcs {
                let s = f.support();
                let centre = |k: &[f64], lo: f64, hi: f64, ord: usize| {
                    let a = k.iter().take_while(|&&t| t <= lo).count();
                    let b = k.iter().take_while(|&&t| t < hi).count();
                    (a.abs_diff(ord.div_ceil(2)), b.abs_diff(ord.div_ceil(2)))
                };
                let (su, eu) = centre(&f.knots_u, eu0, eu1, p[0]);
                let du = s[1] - s[0];
                if du < best_du || (du == best_du && su <= bsu && eu <= beu) {
                    (u0, u1, best_du, bsu, beu) = (s[0], s[1], du, su, eu);
                }
                let (sv, ev) = centre(&f.knots_v, ev0, ev1, p[1]);
                let dv = s[3] - s[2];
                if dv < best_dv || (dv == best_dv && sv <= bsv && ev <= bev) {
                    (v0, v1, best_dv, bsv, bev) = (s[2], s[3], dv, sv, ev);
                }
            }
        } else {
            for f in funcs {
                let s = f.support();
                u0 = u0.min(s[0]);
                u1 = u1.max(s[1]);
                v0 = v0.min(s[2]);
                v1 = v1.max(s[3]);
            }
        }
        if !only_v {
            out.push(MeshLine::const_v(mid(ev0, ev1)?, u0, u1, opts.multiplicity));
        }
        if !only_u {
            out.push(MeshLine::const_u(mid(eu0, eu1)?, v0, v1, opts.multiplicity));
        }
        Ok(())
    }

    /// The structured-mesh lines for function `f`: halve its largest knot intervals.
    fn function_lines(
        f: &BasisFunction,
        mult: u32,
        out: &mut Vec<MeshLine>,
    ) -> Result<(), RefineError> {
        let s = f.support();
        let widest = |k: &[f64]| k.windows(2).map(|w| w[1] - w[0]).fold(0.0f64, f64::max);
        let wu = widest(&f.knots_u);
        for w in f.knots_u.windows(2) {
            if w[1] - w[0] == wu {
                out.push(MeshLine::const_u(mid(w[0], w[1])?, s[2], s[3], mult));
            }
        }
        let wv = widest(&f.knots_v);
        for w in f.knots_v.windows(2) {
            if w[1] - w[0] == wv {
                out.push(MeshLine::const_v(mid(w[0], w[1])?, s[0], s[1], mult));
            }
        }
        Ok(())
    }

    fn insert_all(&mut self, lines: &[MeshLine], opts: &RefineOptions) -> Result<(), RefineError> {
        for l in lines {
            self.check_line(l)?;
        }
        for l in lines {
            self.insert_line_unchecked(*l);
        }
        if opts.close_gaps {
            self.close_gaps(opts.multiplicity);
        }
        self.refresh_supports();
        Ok(())
    }

    /// Refines the elements with the given indices. All lines are chosen before any is
    /// inserted (so the result differs from refining one element at a time).
    pub fn refine_elements(
        &mut self,
        ids: &[usize],
        opts: &RefineOptions,
    ) -> Result<(), RefineError> {
        if let Some(&bad) = ids.iter().find(|&&e| e >= self.elements.len()) {
            return Err(RefineError::NoSuchElement(bad));
        }
        let mut lines = Vec::new();
        for &e in ids {
            let el = &self.elements[e];
            let funcs = el
                .support
                .iter()
                .filter_map(|&b| self.basis[b as usize].as_ref())
                .collect();
            Self::element_lines(self.order, el.rect, funcs, opts, &mut lines)?;
        }
        self.insert_all(&lines, opts)
    }

    /// Refines basis functions by the structured-mesh rule.
    pub fn refine_functions(
        &mut self,
        ids: &[u32],
        opts: &RefineOptions,
    ) -> Result<(), RefineError> {
        let mut sorted = Vec::with_capacity(ids.len());
        for &b in ids {
            sorted.push(
                self.basis_function(b)
                    .ok_or(RefineError::NoSuchFunction(b))?,
            );
        }
        // LRSplines takes the functions in its set order.
        sorted.sort_by_key(|f| f.lrsplines_order_key());
        let mut lines = Vec::new();
        for f in sorted {
            Self::function_lines(f, opts.multiplicity, &mut lines)?;
        }
        self.insert_all(&lines, opts)
    }

    /// Refines where the error is largest until the number of functions has grown by the
    /// factor `1 + beta`: elements (or, for the structured strategy, functions, each
    /// given the summed error of its elements) are taken by decreasing error, each with
    /// the lines chosen on the mesh as it was when the call began (as LRSplines does).
    ///
    /// Only what is refined has its lines chosen, so only it can fail the call (an
    /// interval too small to halve, [`RefineError::NoRoomForKnot`]), and the cost
    /// follows what is refined rather than the size of the mesh. When the first item
    /// fails, the surface is unchanged; when a later one fails, those before it stay
    /// refined and the surface is finished as after a successful call (gaps closed,
    /// support lists rebuilt).
    pub fn refine_by_error(
        &mut self,
        errors: &[f64],
        beta: f64,
        opts: &RefineOptions,
    ) -> Result<(), RefineError> {
        if errors.len() != self.elements.len() {
            return Err(RefineError::ErrorCount {
                expected: self.elements.len(),
                got: errors.len(),
            });
        }
        if !(beta.is_finite() && beta > 0.0) || errors.iter().any(|e| e.is_nan()) {
            return Err(RefineError::InvalidValue);
        }
        let ranked = self.ranked(errors, opts.strategy);
        let target = ((self.num_basis() as f64) * (1.0 + beta)).ceil() as usize;
        self.before = Some(Before::default());
        let (inserted, done) = self.refine_ranked(&ranked, target, opts);
        self.before = None;
        if done.is_err() && !inserted {
            return done;
        }
        if opts.close_gaps {
            self.close_gaps(opts.multiplicity);
        }
        self.refresh_supports();
        done
    }

    /// What `refine_by_error` refines, by decreasing error: element ids, or function ids
    /// for the structured strategy.
    fn ranked(&self, errors: &[f64], strategy: Strategy) -> Vec<usize> {
        let mut structured_ids: Vec<usize> = Vec::new();
        let mut ranked: Vec<(f64, usize)> = if strategy == Strategy::Structured {
            let mut order: Vec<(i64, u32)> = self
                .basis()
                .map(|(id, f)| (f.lrsplines_order_key(), id))
                .collect();
            order.sort_unstable();
            let mut acc: Vec<(f64, usize)> =
                order.iter().map(|&(_, id)| (0.0, id as usize)).collect();
            let pos: std::collections::HashMap<usize, usize> = acc
                .iter()
                .enumerate()
                .map(|(i, &(_, id))| (id, i))
                .collect();
            for (e, el) in self.elements.iter().enumerate() {
                for &b in &el.support {
                    acc[pos[&(b as usize)]].0 += errors[e];
                }
            }
            structured_ids = acc.iter().map(|&(_, id)| id).collect();
            acc.iter().enumerate().map(|(k, &(e, _))| (e, k)).collect()
        } else {
            errors.iter().copied().zip(0..).collect()
        };
        // Largest error first; equal errors by larger index first (LRSplines' order).
        ranked.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)));
        if strategy == Strategy::Structured {
            ranked.iter().map(|&(_, k)| structured_ids[k]).collect()
        } else {
            ranked.iter().map(|&(_, e)| e).collect()
        }
    }

    /// Inserts the lines of the ranked items in turn until the basis has `target`
    /// functions; returns whether any line was inserted, and the first error.
    fn refine_ranked(
        &mut self,
        ranked: &[usize],
        target: usize,
        opts: &RefineOptions,
    ) -> (bool, Result<(), RefineError>) {
        let mut inserted = false;
        for &i in ranked {
            if self.num_basis() >= target {
                break;
            }
            let mut lines = Vec::new();
            let chosen = self
                .original_lines(i, opts, &mut lines)
                .and_then(|()| lines.iter().try_for_each(|l| self.check_line(l)));
            if let Err(e) = chosen {
                return (inserted, Err(e));
            }
            for l in lines {
                self.insert_line_unchecked(l);
            }
            inserted = true;
        }
        (inserted, Ok(()))
    }

    /// The lines the strategy chooses for item `i` (an element, or a function for the
    /// structured strategy) on the mesh as it was when `self.before` began recording.
    fn original_lines(
        &self,
        i: usize,
        opts: &RefineOptions,
        out: &mut Vec<MeshLine>,
    ) -> Result<(), RefineError> {
        let before = self.before.as_ref().expect("called while recording");
        // A function removed since is in `before`; one still in its slot is unchanged.
        let function = |id: u32| {
            before
                .functions
                .get(&id)
                .or_else(|| self.basis_function(id))
        };
        if opts.strategy == Strategy::Structured {
            let id = i as u32;
            let f = function(id).ok_or(RefineError::NoSuchFunction(id))?;
            return Self::function_lines(f, opts.multiplicity, out);
        }
        let el = &self.elements[i];
        let rect = before.rects.get(&(i as u32)).copied().unwrap_or(el.rect);
        // Support lists are rebuilt only after the insertions, so this one still names
        // the functions supported on the element when recording began.
        let funcs = el.support.iter().filter_map(|&b| function(b)).collect();
        Self::element_lines(self.order, rect, funcs, opts, out)
    }

    /// Where two collinear lines end on opposite sides of one element, join them across
    /// it; repeat while that changes the basis. Only elements near line ends made since
    /// the last pass are examined: a gap can only appear where a line ends.
    pub(crate) fn close_gaps(&mut self, mult: u32) {
        loop {
            let n = self.num_basis();
            let points = std::mem::take(&mut self.gap_points);
            let mut cand = std::mem::take(&mut self.gap_elements);
            for p in points {
                // The index tests closed rectangles, so every element it reports
                // contains the point.
                self.element_index
                    .for_each_meeting(&[p[0], p[0], p[1], p[1]], |e, _| cand.push(e));
            }
            cand.sort_unstable();
            cand.dedup();
            let (mut cu, mut cv) = (Vec::new(), Vec::new());
            for e in cand {
                let [u0, u1, v0, v1] = self.elements[e as usize].rect;
                // The values of the lines of `dir` strictly inside (lo, hi) that stop
                // (or start) at `at`: one per line, so two lines at one value count twice.
                let ends = |dir: Dir, lo: f64, hi: f64, at_stop: bool, at: f64| -> Vec<f64> {
                    let mut x: Vec<f64> = Vec::new();
                    self.line_index.for_each_between(dir, lo, hi, |i| {
                        if let Some(m) = self.lines[i as usize]
                            && if at_stop { m.stop == at } else { m.start == at }
                        {
                            x.push(m.value);
                        }
                    });
                    x.sort_by(f64::total_cmp);
                    x
                };
                let left = ends(Dir::V, v0, v1, true, u0);
                let right = ends(Dir::V, v0, v1, false, u1);
                for v in left.iter().filter(|v| right.contains(v)) {
                    cv.push(MeshLine::const_v(*v, u0, u1, mult));
                }
                let bottom = ends(Dir::U, u0, u1, true, v0);
                let top = ends(Dir::U, u0, u1, false, v1);
                for u in top.iter().filter(|u| bottom.contains(u)) {
                    cu.push(MeshLine::const_u(*u, v0, v1, mult));
                }
            }
            for l in cu.into_iter().chain(cv) {
                self.insert_line_unchecked(l);
            }
            if self.num_basis() == n {
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::io;
    use super::*;

    /// A biquadratic over [0, 90] x [0, 60], refined in one corner so that it is not a
    /// tensor product, with smooth non-polynomial heights.
    fn locally_refined() -> LrSurface {
        let ku: Vec<f64> = [
            0.0, 0.0, 0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0, 90.0, 90.0,
        ]
        .into();
        let kv: Vec<f64> = [0.0, 0.0, 0.0, 15.0, 30.0, 45.0, 60.0, 60.0, 60.0].into();
        let (nu, nv) = (ku.len() - 3, kv.len() - 3);
        let h: Vec<f64> = (0..nu * nv)
            .map(|k| ((k % nu) as f64 * 0.7).sin() * 3.0 + ((k / nu) as f64 * 0.4).cos())
            .collect();
        let mut s = LrSurface::from_tensor([3, 3], &ku, &kv, &h, 1).unwrap();
        s.insert_line(MeshLine::const_u(37.5, 15.0, 60.0, 1))
            .unwrap();
        s.insert_line(MeshLine::const_v(22.5, 0.0, 60.0, 1))
            .unwrap();
        s
    }

    #[test]
    fn cut_into_tiles_and_joined_again_the_surface_is_unchanged() {
        let s = locally_refined();
        let cuts_u = [0.0, 30.0, 50.0, 90.0];
        let cuts_v = [0.0, 20.0, 60.0];
        let mut parts = Vec::new();
        for j in 0..2 {
            for i in 0..3 {
                let r = [cuts_u[i], cuts_u[i + 1], cuts_v[j], cuts_v[j + 1]];
                let part = s.restricted(r).unwrap();
                assert_eq!(part.domain(), r);
                parts.push(part);
            }
        }
        let joined = LrSurface::union(&parts).unwrap();
        assert_eq!(joined.domain(), s.domain());
        for k in 0..500 {
            let (u, v) = (
                90.0 * ((k * 37) % 500) as f64 / 500.0,
                60.0 * k as f64 / 500.0,
            );
            let want = s.point(u, v).unwrap()[0];
            for (part, name) in parts
                .iter()
                .map(|p| (p, "tile"))
                .chain([(&joined, "union")])
            {
                let d = part.domain();
                if d[0] <= u && u <= d[1] && d[2] <= v && v <= d[3] {
                    let got = part.point(u, v).unwrap()[0];
                    assert!(
                        (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                        "{name} at ({u}, {v}): {got} vs {want}"
                    );
                }
            }
        }
        // The cuts are lines of full multiplicity in the union.
        let at_cut = joined
            .lines()
            .into_iter()
            .filter(|l| l.const_dir == Dir::U && l.value == 30.0)
            .map(|l| l.multiplicity)
            .max();
        assert_eq!(at_cut, Some(3));
        // A gap or an overlap is no tiling.
        assert!(LrSurface::union(&parts[1..]).is_none());
        let mut twice = parts.clone();
        twice.push(parts[0].clone());
        assert!(LrSurface::union(&twice).is_none());
    }

    /// Order 2, three elements per direction; the middle one is one ulp wide in both, so
    /// it has no room for a knot in either.
    fn with_a_full_element() -> LrSurface {
        let k = [0.0, 0.0, 1.0, 1.0f64.next_up(), 2.0, 2.0];
        LrSurface::from_tensor([2, 2], &k, &k, &[0.0; 16], 1).expect("tensor")
    }

    #[test]
    fn an_element_that_is_not_refined_cannot_fail_refine_by_error() {
        let mut s = with_a_full_element();
        let full = 4;
        let mut errors = vec![1.0; s.num_elements()];
        errors[0] = 10.0;
        errors[full] = 0.0;
        let before = s.num_basis();
        s.refine_by_error(&errors, 0.01, &RefineOptions::default())
            .expect("only element 0 is refined");
        assert!(s.num_basis() > before);
        let rect = [1.0, 1.0f64.next_up(), 1.0, 1.0f64.next_up()];
        assert!(s.elements().iter().any(|e| e.rect == rect));
    }

    /// `refine_by_error` as LRSplines writes it: every item's lines chosen on the mesh
    /// before any is inserted, then inserted item by item up to the target.
    fn refined_with_all_lines_chosen_first(
        s: &LrSurface,
        errors: &[f64],
        beta: f64,
        opts: &RefineOptions,
    ) -> LrSurface {
        let mut per = Vec::new();
        for i in s.ranked(errors, opts.strategy) {
            let mut lines = Vec::new();
            if opts.strategy == Strategy::Structured {
                let f = s.basis_function(i as u32).expect("live");
                LrSurface::function_lines(f, opts.multiplicity, &mut lines).expect("room");
            } else {
                let el = &s.elements[i];
                let funcs = el
                    .support
                    .iter()
                    .map(|&b| s.basis_function(b).expect("live"));
                LrSurface::element_lines(s.order, el.rect, funcs.collect(), opts, &mut lines)
                    .expect("room");
            }
            per.push(lines);
        }
        let mut t = s.clone();
        let target = ((s.num_basis() as f64) * (1.0 + beta)).ceil() as usize;
        for lines in per {
            if t.num_basis() >= target {
                break;
            }
            for l in lines {
                t.insert_line_unchecked(l);
            }
        }
        if opts.close_gaps {
            t.close_gaps(opts.multiplicity);
        }
        t.refresh_supports();
        t
    }

    #[test]
    fn refine_by_error_chooses_each_elements_lines_on_the_mesh_as_the_call_found_it() {
        let k = [0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 5.0, 5.0];
        let c: Vec<f64> = (0..49).map(f64::from).collect();
        let s = LrSurface::from_tensor([3, 3], &k, &k, &c, 1).expect("tensor");
        // Equal errors are taken by decreasing index, so neighbours are refined in turn
        // and later ones have been split, or lost functions, before their turn.
        let errors = vec![1.0; s.num_elements()];
        for strategy in [Strategy::FullSpan, Strategy::MinSpan, Strategy::Structured] {
            let opts = RefineOptions {
                strategy,
                ..RefineOptions::default()
            };
            let want = refined_with_all_lines_chosen_first(&s, &errors, 0.6, &opts);
            let mut got = s.clone();
            got.refine_by_error(&errors, 0.6, &opts).expect("refined");
            assert_eq!(io::write(&got), io::write(&want), "{strategy:?}");
        }
    }

    #[test]
    fn a_refined_element_without_room_fails_refine_by_error_and_changes_nothing() {
        let mut s = with_a_full_element();
        let full = 4;
        let mut errors = vec![1.0; s.num_elements()];
        errors[full] = 10.0;
        let before = io::write(&s);
        let t = 1.0f64.next_up();
        assert_eq!(
            s.refine_by_error(&errors, 0.01, &RefineOptions::default()),
            Err(RefineError::NoRoomForKnot(1.0, t))
        );
        assert_eq!(io::write(&s), before);
    }

    #[test]
    fn a_later_element_without_room_fails_refine_by_error_on_a_consistent_surface() {
        let mut s = with_a_full_element();
        let full = 4;
        let mut errors = vec![1.0; s.num_elements()];
        errors[0] = 10.0;
        errors[full] = 5.0;
        let before = s.num_basis();
        let t = 1.0f64.next_up();
        assert_eq!(
            s.refine_by_error(&errors, 1.0, &RefineOptions::default()),
            Err(RefineError::NoRoomForKnot(1.0, t))
        );
        assert!(s.num_basis() > before, "element 0 stays refined");
        for e in s.elements() {
            let (u, v) = (0.5 * (e.umin() + e.umax()), 0.5 * (e.vmin() + e.vmax()));
            let sum = s.basis_sum(u, v).expect("inside");
            assert!((sum - 1.0).abs() < 1e-12, "{:?}: {sum}", e.rect);
        }
    }
}
