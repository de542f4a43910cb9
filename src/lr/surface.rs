//! The LR B-spline surface: its basis functions, mesh lines and elements, the spatial
//! indexes over them, construction from a tensor product, and point evaluation through
//! the basis functions (the reference path; [`super::bezier::Evaluator`] is the fast one).

use std::collections::HashMap;

use super::basis::BasisFunction;
use super::element::{Element, contains_rect};
use super::index::RectIndex;
use super::knot_table::{KnotTable, knot_hash};
use super::knots::{Dir, EndMultiplicity, MeshLine, canon, check_end_multiplicity, key};
use super::line_index::LineIndex;
use super::split::Piece;

/// Orders above this are refused: evaluation keeps its recursion tables on the stack.
pub const MAX_ORDER: usize = 15;

/// Why a surface could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BuildError {
    /// An order below 2 (piecewise constant) or above [`MAX_ORDER`].
    #[error("order {0} is not supported (2..={MAX_ORDER})")]
    Order(usize),
    /// Dimension 0.
    #[error("dimension must be at least 1")]
    Dimension,
    /// Too few knots, a decreasing pair, a non-finite knot, more than `order` equal
    /// knots at an end or an interior knot repeated more than `order` times, in
    /// direction `dir` (0 = u).
    #[error("knot vector in direction {dir} is invalid: {why}")]
    Knots {
        /// 0 for u, 1 for v.
        dir: usize,
        /// What is wrong with it.
        why: KnotProblem,
    },
    /// The knot vector starts or ends with fewer than `order` equal knots.
    #[error("knot vector in direction {0} is not open (first and last `order` knots equal)")]
    NotOpen(usize),
    /// `coefs.len()` is not `n_u * n_v * dim`.
    #[error("expected {expected} coefficients, got {got}")]
    CoefCount {
        /// `n_u * n_v * dim`.
        expected: usize,
        /// What was given.
        got: usize,
    },
    /// A non-finite coefficient.
    #[error("coefficient {0} is not finite")]
    NonFinite(usize),
}

/// Why a point could not be evaluated.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// The point is outside the domain (or NaN).
    #[error("({u}, {v}) is outside the domain")]
    OutsideDomain {
        /// The first parameter.
        u: f64,
        /// The second parameter.
        v: f64,
    },
    /// The element's support list was not rebuilt after the basis or the element
    /// changed, so the functions it names are not the ones supported there.
    #[error("element {element} has a stale support list")]
    StaleSupport {
        /// The element containing the point.
        element: usize,
    },
}

/// Why [`LrSurface::set_coefficients`] refused the coefficients it was given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CoefError {
    /// Dimension 0.
    #[error("dimension must be at least 1")]
    Dimension,
    /// Not `dim` values.
    #[error("basis function {id}: expected {expected} coefficient values, got {got}")]
    Count {
        /// The function's id.
        id: u32,
        /// The surface's dimension.
        expected: usize,
        /// How many were given.
        got: usize,
    },
    /// A NaN or infinite value.
    #[error("basis function {id}: coefficient is not finite")]
    NonFinite {
        /// The function's id.
        id: u32,
    },
    /// No live function of that id.
    #[error("basis function {id} does not exist")]
    NoSuchFunction {
        /// The id asked for.
        id: u32,
    },
}

/// What is wrong with a knot vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KnotProblem {
    /// Fewer than `2 * order` knots.
    TooFew,
    /// `t[i] > t[i + 1]` at this index.
    Decreasing(usize),
    /// A NaN or infinite knot at this index.
    NonFinite(usize),
    /// An interior knot repeated more than `order` times, at this index.
    Multiplicity(usize),
    /// More than `order` equal knots at one end.
    EndMultiplicity(EndMultiplicity),
}

impl std::fmt::Display for KnotProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            KnotProblem::TooFew => write!(f, "too few knots"),
            KnotProblem::Decreasing(i) => write!(f, "decreasing at index {i}"),
            KnotProblem::NonFinite(i) => write!(f, "not finite at index {i}"),
            KnotProblem::Multiplicity(i) => write!(f, "multiplicity above order at index {i}"),
            KnotProblem::EndMultiplicity(e) => write!(f, "{e}"),
        }
    }
}

/// An LR B-spline surface of orders `order = [p_u, p_v]` (degree + 1) into `R^dim`.
#[derive(Clone, Debug)]
pub struct LrSurface {
    pub(crate) order: [usize; 2],
    pub(crate) dim: usize,
    pub(crate) rational: bool,
    pub(crate) domain: [f64; 4],
    /// Slab of basis functions; `None` marks a free slot (reused lowest-first).
    pub(crate) basis: Vec<Option<BasisFunction>>,
    pub(crate) free: Vec<u32>,
    pub(crate) n_basis: usize,
    /// Slab ids by exact knots, to merge a new function into an identical one.
    pub(crate) lookup: KnotTable,
    pub(crate) basis_index: RectIndex,
    pub(crate) elements: Vec<Element>,
    pub(crate) element_index: RectIndex,
    /// Slab of mesh lines; `lines_order` gives the file order (LRSplines appends a merged
    /// line at the end and drops the lines it absorbed).
    pub(crate) lines: Vec<Option<MeshLine>>,
    pub(crate) line_free: Vec<u32>,
    pub(crate) line_seq: Vec<u64>,
    pub(crate) next_seq: u64,
    pub(crate) line_index: LineIndex,
    /// Elements whose support list must be rebuilt before it is next read.
    pub(crate) dirty: Vec<u32>,
    pub(crate) dirty_flag: Vec<bool>,
    /// Per function slot, the support refresh during which its function was made
    /// (`epoch` counts refreshes); `fresh` lists the slots filled since the last one.
    /// A support list only needs its new functions added: every older function it
    /// names is unchanged unless its slot is empty or was refilled since.
    pub(crate) born: Vec<u64>,
    pub(crate) epoch: u64,
    pub(crate) fresh: Vec<u32>,
    /// Line ends and elements made since the last gap-closing pass (see `close_gaps`).
    pub(crate) gap_points: Vec<[f64; 2]>,
    pub(crate) gap_elements: Vec<u32>,
    /// While set, what line insertion changes is first copied here (see [`Before`]).
    pub(crate) before: Option<Before>,
}

/// The parts of the mesh that changed since recording began, as they were then.
///
/// `refine_by_error` chooses each element's lines from the mesh as it was when the call
/// began (LRSplines' order), but only learns which elements it refines by inserting
/// lines. Copying what insertion overwrites, when it overwrites it, lets the lines be
/// chosen one element at a time at a cost proportional to what is refined, instead of
/// choosing lines for every element up front.
#[derive(Clone, Debug, Default)]
pub(crate) struct Before {
    /// The rectangles of the elements split since, by element id.
    pub(crate) rects: HashMap<u32, [f64; 4]>,
    /// The functions removed since, by id. Only a first removal is kept: a freed id is
    /// reused, and a later removal under the same id is of a function made since.
    pub(crate) functions: HashMap<u32, BasisFunction>,
}

/// Whether two knot vectors are the same bits (-0.0 as 0.0).
fn same_knots(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(&x, &y)| key(x) == key(y))
}

fn check_knots(dir: usize, order: usize, t: &[f64]) -> Result<(), BuildError> {
    let err = |why| Err(BuildError::Knots { dir, why });
    if t.len() < 2 * order {
        return err(KnotProblem::TooFew);
    }
    for (i, x) in t.iter().enumerate() {
        if !x.is_finite() {
            return err(KnotProblem::NonFinite(i));
        }
    }
    for i in 0..t.len() - 1 {
        if t[i] > t[i + 1] {
            return err(KnotProblem::Decreasing(i));
        }
    }
    check_end_multiplicity(t, order).map_err(|e| BuildError::Knots {
        dir,
        why: KnotProblem::EndMultiplicity(e),
    })?;
    if t[0] != t[order - 1] || t[t.len() - 1] != t[t.len() - order] {
        return Err(BuildError::NotOpen(dir));
    }
    let mut run = 1;
    for i in 1..t.len() {
        run = if t[i] == t[i - 1] { run + 1 } else { 1 };
        if run > order && i >= order && i < t.len() - order {
            return err(KnotProblem::Multiplicity(i));
        }
    }
    Ok(())
}

impl LrSurface {
    /// A tensor-product surface: open knot vectors `knots_u`, `knots_v` for orders
    /// `order`, and `n_u * n_v` coefficients of `dim` values each, u running fastest
    /// (coefficient `(i, j)` starts at `(i + n_u * j) * dim`).
    pub fn from_tensor(
        order: [usize; 2],
        knots_u: &[f64],
        knots_v: &[f64],
        coefs: &[f64],
        dim: usize,
    ) -> Result<Self, BuildError> {
        for &p in &order {
            if !(2..=MAX_ORDER).contains(&p) {
                return Err(BuildError::Order(p));
            }
        }
        if dim == 0 {
            return Err(BuildError::Dimension);
        }
        check_knots(0, order[0], knots_u)?;
        check_knots(1, order[1], knots_v)?;
        let ku: Vec<f64> = knots_u.iter().map(|&x| canon(x)).collect();
        let kv: Vec<f64> = knots_v.iter().map(|&x| canon(x)).collect();
        let nu = ku.len() - order[0];
        let nv = kv.len() - order[1];
        if coefs.len() != nu * nv * dim {
            return Err(BuildError::CoefCount {
                expected: nu * nv * dim,
                got: coefs.len(),
            });
        }
        if let Some(i) = coefs.iter().position(|c| !c.is_finite()) {
            return Err(BuildError::NonFinite(i));
        }
        let domain = [ku[order[0] - 1], ku[nu], kv[order[1] - 1], kv[nv]];
        let mut s = LrSurface::empty(order, dim, false, domain);
        for j in 0..nv {
            for i in 0..nu {
                let at = (i + nu * j) * dim;
                s.add_function(BasisFunction {
                    knots_u: ku[i..=i + order[0]].to_vec(),
                    knots_v: kv[j..=j + order[1]].to_vec(),
                    weight: 1.0,
                    coef: coefs[at..at + dim].to_vec(),
                });
            }
        }
        // Mesh lines in LRSplines' order: constant-u lines by increasing u, then
        // constant-v lines, each with the knot's multiplicity.
        for (dir, k) in [(Dir::U, &ku), (Dir::V, &kv)] {
            let (lo, hi) = if dir == Dir::U {
                (domain[2], domain[3])
            } else {
                (domain[0], domain[1])
            };
            let mut i = 0;
            while i < k.len() {
                let mut m = 1;
                while i + m < k.len() && k[i + m] == k[i] {
                    m += 1;
                }
                s.push_line(MeshLine {
                    const_dir: dir,
                    value: k[i],
                    start: lo,
                    stop: hi,
                    multiplicity: m as u32,
                });
                i += m;
            }
        }
        let uniq = |k: &[f64]| {
            let mut x = k.to_vec();
            x.dedup();
            x
        };
        let (uu, vv) = (uniq(&ku), uniq(&kv));
        for j in 0..vv.len() - 1 {
            for i in 0..uu.len() - 1 {
                s.push_element([uu[i], uu[i + 1], vv[j], vv[j + 1]]);
            }
        }
        s.refresh_supports();
        s.gap_points.clear();
        s.gap_elements.clear();
        Ok(s)
    }

    pub(crate) fn empty(order: [usize; 2], dim: usize, rational: bool, domain: [f64; 4]) -> Self {
        LrSurface {
            order,
            dim,
            rational,
            domain,
            basis: Vec::new(),
            free: Vec::new(),
            n_basis: 0,
            lookup: KnotTable::new(),
            basis_index: RectIndex::new(domain),
            elements: Vec::new(),
            element_index: RectIndex::new(domain),
            lines: Vec::new(),
            line_free: Vec::new(),
            line_seq: Vec::new(),
            next_seq: 0,
            line_index: LineIndex::new(),
            dirty: Vec::new(),
            dirty_flag: Vec::new(),
            born: Vec::new(),
            epoch: 0,
            fresh: Vec::new(),
            gap_points: Vec::new(),
            gap_elements: Vec::new(),
            before: None,
        }
    }

    /// Orders (degree + 1) in u and v.
    #[must_use]
    pub fn order(&self) -> [usize; 2] {
        self.order
    }
    /// Number of values per coefficient.
    #[must_use]
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// The rational flag of the `.lr` header (kept for round trips; evaluation treats
    /// coefficients as polynomial).
    #[must_use]
    pub fn rational(&self) -> bool {
        self.rational
    }
    /// The parameter domain `[umin, umax, vmin, vmax]`.
    #[must_use]
    pub fn domain(&self) -> [f64; 4] {
        self.domain
    }
    /// Number of basis functions.
    #[must_use]
    pub fn num_basis(&self) -> usize {
        self.n_basis
    }
    /// Number of elements.
    #[must_use]
    pub fn num_elements(&self) -> usize {
        self.elements.len()
    }
    /// Number of mesh lines.
    #[must_use]
    pub fn num_lines(&self) -> usize {
        self.lines.len() - self.line_free.len()
    }

    /// The basis functions with their ids, in id order.
    pub fn basis(&self) -> impl Iterator<Item = (u32, &BasisFunction)> {
        self.basis
            .iter()
            .enumerate()
            .filter_map(|(i, b)| b.as_ref().map(|b| (i as u32, b)))
    }

    /// The basis function with id `id`.
    #[must_use]
    pub fn basis_function(&self, id: u32) -> Option<&BasisFunction> {
        self.basis.get(id as usize).and_then(Option::as_ref)
    }

    /// Gives every basis function the coefficient `f(function)`, `dim` finite values, and
    /// the surface the dimension `dim`, visiting the functions in id order. Knots and
    /// weights are untouched, so the mesh, the basis and the support lists stay as they
    /// are; only the map changes. This is how a surface is fitted to data after its mesh
    /// is refined, and how a mesh refined carrying one map (say the identity, to know
    /// its coefficients) is given another. When any coefficient is refused, nothing
    /// changes.
    pub fn set_coefficients(
        &mut self,
        dim: usize,
        mut f: impl FnMut(&BasisFunction) -> Vec<f64>,
    ) -> Result<(), CoefError> {
        if dim == 0 {
            return Err(CoefError::Dimension);
        }
        let mut new = Vec::with_capacity(self.n_basis);
        for (id, b) in self.basis() {
            let c = f(b);
            if c.len() != dim {
                return Err(CoefError::Count {
                    id,
                    expected: dim,
                    got: c.len(),
                });
            }
            if !c.iter().all(|x| x.is_finite()) {
                return Err(CoefError::NonFinite { id });
            }
            new.push((id, c));
        }
        for (id, c) in new {
            if let Some(b) = self.basis[id as usize].as_mut() {
                b.coef = c;
            }
        }
        self.dim = dim;
        Ok(())
    }

    /// Gives the basis function `id` the coefficient `coef` (the surface's dimension
    /// long, finite): how the tile stitch moves the few functions along a border.
    pub fn set_coefficient(&mut self, id: u32, coef: &[f64]) -> Result<(), CoefError> {
        if coef.len() != self.dim {
            return Err(CoefError::Count {
                id,
                expected: self.dim,
                got: coef.len(),
            });
        }
        if !coef.iter().all(|x| x.is_finite()) {
            return Err(CoefError::NonFinite { id });
        }
        match self.basis.get_mut(id as usize).and_then(Option::as_mut) {
            Some(b) => {
                b.coef.clear();
                b.coef.extend_from_slice(coef);
                Ok(())
            }
            None => Err(CoefError::NoSuchFunction { id }),
        }
    }

    /// The elements, in LRSplines' order (a split element keeps its lower half, the upper
    /// half is appended).
    #[must_use]
    pub fn elements(&self) -> &[Element] {
        &self.elements
    }

    /// The mesh lines in file order.
    #[must_use]
    pub fn lines(&self) -> Vec<MeshLine> {
        let mut ids: Vec<usize> = (0..self.lines.len())
            .filter(|&i| self.lines[i].is_some())
            .collect();
        ids.sort_by_key(|&i| self.line_seq[i]);
        ids.into_iter().filter_map(|i| self.lines[i]).collect()
    }

    /// Adds a function, merging it into an identical one (same knots) if present:
    /// `c = (w1 c1 + w2 c2) / (w1 + w2)`, `w = w1 + w2`, so `w c` adds up.
    pub(crate) fn add_function(&mut self, b: BasisFunction) -> u32 {
        let h = knot_hash(&b.knots_u, &b.knots_v);
        match self.merge(h, &b.knots_u, &b.knots_v, b.weight, &b.coef) {
            Some(id) => id,
            None => self.insert_new(h, b),
        }
    }

    /// [`Self::add_function`] for a piece of a split function with coefficient `coef`;
    /// only a piece that is a new function allocates.
    pub(crate) fn add_piece(&mut self, p: &Piece, coef: &[f64]) -> u32 {
        let h = knot_hash(p.knots(0), p.knots(1));
        match self.merge(h, p.knots(0), p.knots(1), p.weight, coef) {
            Some(id) => id,
            None => self.insert_new(h, p.function(coef)),
        }
    }

    /// Merges weight `weight` and coefficient `coef` into the function with knots
    /// `ku` x `kv` (hash `h`), if there is one, and returns its id.
    fn merge(&mut self, h: u64, ku: &[f64], kv: &[f64], weight: f64, coef: &[f64]) -> Option<u32> {
        let basis = &self.basis;
        let id = self.lookup.find(h, |id| {
            basis[id as usize]
                .as_ref()
                .is_some_and(|f| same_knots(&f.knots_u, ku) && same_knots(&f.knots_v, kv))
        })?;
        let old = self.basis[id as usize]
            .as_mut()
            .expect("lookup points at a live function");
        let w = old.weight + weight;
        for (c, n) in old.coef.iter_mut().zip(coef) {
            *c = (old.weight * *c + weight * n) / w;
        }
        old.weight = w;
        Some(id)
    }

    /// Adds `b` (knot hash `h`), which no function equals, under the lowest free id.
    fn insert_new(&mut self, h: u64, b: BasisFunction) -> u32 {
        let sup = b.support();
        let id = match self.free.pop() {
            Some(id) => {
                self.basis[id as usize] = Some(b);
                self.born[id as usize] = self.epoch;
                id
            }
            None => {
                self.basis.push(Some(b));
                self.born.push(self.epoch);
                (self.basis.len() - 1) as u32
            }
        };
        self.fresh.push(id);
        self.lookup.insert(h, id);
        self.basis_index.insert(id, sup);
        self.n_basis += 1;
        // No elements are marked here. Surfaces are built with their functions before
        // their elements (each pushed element is marked), and in refinement a new
        // function is a child of a removed one, inside its support, whose elements
        // were marked when it was removed.
        id
    }

    #[cfg(test)]
    pub(crate) fn remove_function(&mut self, id: u32) -> BasisFunction {
        let b = self.take_function(id);
        self.mark_region(&b.support());
        b
    }

    /// [`Self::remove_function`] without marking the elements under the function, for a
    /// caller that removes several and marks the region they cover once.
    pub(crate) fn take_function(&mut self, id: u32) -> BasisFunction {
        let b = self.basis[id as usize]
            .take()
            .expect("removing a live function");
        self.lookup.remove(knot_hash(&b.knots_u, &b.knots_v), id);
        let sup = b.support();
        if let Some(before) = &mut self.before {
            before.functions.entry(id).or_insert_with(|| b.clone());
        }
        self.basis_index.remove(id, sup);
        // Lowest free id is reused first, which keeps numbering deterministic.
        let at = self.free.partition_point(|&x| x > id);
        self.free.insert(at, id);
        self.n_basis -= 1;
        b
    }

    pub(crate) fn push_element(&mut self, rect: [f64; 4]) -> u32 {
        let id = self.elements.len() as u32;
        self.elements.push(Element {
            rect,
            support: Vec::new(),
        });
        self.element_index.insert(id, rect);
        self.dirty_flag.push(false);
        self.mark(id);
        id
    }

    /// Splits element `e` at `x` in direction `dir`: `e` keeps the lower part and the
    /// upper part is appended (LRSplines' numbering, so element ids agree with it).
    pub(crate) fn split_element(&mut self, e: u32, dir: Dir, x: f64) {
        let old = self.elements[e as usize].rect;
        if let Some(before) = &mut self.before {
            before.rects.entry(e).or_insert(old);
        }
        let (mut lo, mut hi) = (old, old);
        let d = dir.index() * 2;
        lo[d + 1] = x;
        hi[d] = x;
        self.element_index.remove(e, old);
        self.elements[e as usize].rect = lo;
        self.element_index.insert(e, lo);
        self.mark(e);
        // The upper half starts from the lower half's list: a function made before the
        // last refresh that covers either half covers the whole element (its support
        // ends on lines that did not cross the element then).
        let inherited = self.elements[e as usize].support.clone();
        let hi_id = self.push_element(hi);
        self.elements[hi_id as usize].support = inherited;
    }

    pub(crate) fn push_line(&mut self, l: MeshLine) -> u32 {
        let id = match self.line_free.pop() {
            Some(id) => {
                self.lines[id as usize] = Some(l);
                self.line_seq[id as usize] = self.next_seq;
                id
            }
            None => {
                self.lines.push(Some(l));
                self.line_seq.push(self.next_seq);
                (self.lines.len() - 1) as u32
            }
        };
        self.next_seq += 1;
        self.line_index.insert(id, &l);
        id
    }

    pub(crate) fn remove_line(&mut self, id: u32) {
        if let Some(l) = self.lines[id as usize].take() {
            self.line_index.remove(id, &l);
            self.line_free.push(id);
        }
    }

    fn mark(&mut self, e: u32) {
        if !self.dirty_flag[e as usize] {
            self.dirty_flag[e as usize] = true;
            self.dirty.push(e);
        }
    }

    /// Marks every element whose interior meets `r`.
    pub(crate) fn mark_region(&mut self, r: &[f64; 4]) {
        let index = &self.element_index;
        let (flags, dirty) = (&mut self.dirty_flag, &mut self.dirty);
        index.for_each_overlapping(r, |e, _| {
            if !flags[e as usize] {
                flags[e as usize] = true;
                dirty.push(e);
            }
        });
    }

    /// Rebuilds the support lists of the elements touched since the last call.
    ///
    /// A touched element keeps the functions of its old list that are unchanged (made
    /// before the last refresh, still in their slot) and still cover it, and gains the
    /// functions made since that cover it, found from each new function's support in
    /// the element index. New functions are few and elements do not overlap, so this
    /// costs much less than asking the function index, whose supports overlap by the
    /// order squared, about every touched element.
    pub(crate) fn refresh_supports(&mut self) {
        let dirty = std::mem::take(&mut self.dirty);
        let epoch = self.epoch;
        for &e in &dirty {
            let rect = self.elements[e as usize].rect;
            let (basis, born) = (&self.basis, &self.born);
            self.elements[e as usize].support.retain(|&b| {
                born[b as usize] < epoch
                    && basis[b as usize]
                        .as_ref()
                        .is_some_and(|f| contains_rect(&f.support(), &rect))
            });
        }
        let mut fresh = std::mem::take(&mut self.fresh);
        fresh.sort_unstable();
        fresh.dedup();
        for &b in &fresh {
            let Some(f) = self.basis[b as usize].as_ref() else {
                continue;
            };
            let sup = f.support();
            let (elements, flags) = (&mut self.elements, &self.dirty_flag);
            self.element_index.for_each_overlapping(&sup, |e, r| {
                // Only touched elements are rebuilt: every element under a new function
                // was touched when the function it came from was removed.
                if flags[e as usize] && contains_rect(&sup, r) {
                    elements[e as usize].support.push(b);
                }
            });
        }
        for &e in &dirty {
            self.dirty_flag[e as usize] = false;
            let sup = &mut self.elements[e as usize].support;
            sup.sort_unstable();
            sup.dedup();
        }
        fresh.clear();
        self.fresh = fresh;
        self.epoch += 1;
    }

    /// The element containing `(u, v)`: half-open `[min, max)` in each direction, closed
    /// at the upper end of the domain. `None` outside the domain or for NaN.
    #[must_use]
    pub fn element_at(&self, u: f64, v: f64) -> Option<usize> {
        let d = self.domain;
        if !(d[0] <= u && u <= d[1] && d[2] <= v && v <= d[3]) {
            return None;
        }
        let mut best: Option<u32> = None;
        self.element_index.for_point(u, v, |id, r| {
            let inu = r[0] <= u && (u < r[1] || (u == r[1] && r[1] == d[1]));
            let inv = r[2] <= v && (v < r[3] || (v == r[3] && r[3] == d[3]));
            if inu && inv && best.is_none_or(|b| id < b) {
                best = Some(id);
            }
        });
        best.map(|b| b as usize)
    }

    /// The element containing `(u, v)` and the functions supported on it.
    ///
    /// Between a change to the mesh and [`Self::refresh_supports`] an element's support
    /// list may name removed functions, or other functions under reused ids. That is
    /// reported as its own error, so that a bookkeeping fault never reads as a point off
    /// the surface, nor gives a value from the wrong functions.
    fn element_support(
        &self,
        u: f64,
        v: f64,
    ) -> Result<(&Element, Vec<&BasisFunction>), EvalError> {
        let element = self
            .element_at(u, v)
            .ok_or(EvalError::OutsideDomain { u, v })?;
        let el = &self.elements[element];
        if self.dirty_flag[element] {
            return Err(EvalError::StaleSupport { element });
        }
        let funcs = el
            .support
            .iter()
            .map(|&b| self.basis[b as usize].as_ref())
            .collect::<Option<Vec<_>>>()
            .ok_or(EvalError::StaleSupport { element })?;
        Ok((el, funcs))
    }

    /// Value and derivatives at `(u, v)` through the basis functions: `6 * dim` values,
    /// the value then du, dv, duu, duv, dvv, each `dim` long.
    pub fn evaluate(&self, u: f64, v: f64) -> Result<Vec<f64>, EvalError> {
        let (el, funcs) = self.element_support(u, v)?;
        let dim = self.dim;
        let mut out = vec![0.0; 6 * dim];
        for f in funcs {
            let n = f.eval_on(&el.rect, u, v);
            for (k, nk) in n.iter().enumerate() {
                let s = f.weight * nk;
                for (o, c) in out[k * dim..(k + 1) * dim].iter_mut().zip(&f.coef) {
                    *o += s * c;
                }
            }
        }
        Ok(out)
    }

    /// The value at `(u, v)` (`dim` values).
    pub fn point(&self, u: f64, v: f64) -> Result<Vec<f64>, EvalError> {
        self.evaluate(u, v).map(|mut x| {
            x.truncate(self.dim);
            x
        })
    }

    /// `sum_i w_i B_i(u, v)`, which is 1 everywhere on the domain for a valid LR mesh.
    pub fn basis_sum(&self, u: f64, v: f64) -> Result<f64, EvalError> {
        let (el, funcs) = self.element_support(u, v)?;
        Ok(funcs
            .iter()
            .map(|f| f.weight * f.eval_on(&el.rect, u, v)[0])
            .sum())
    }

    /// Compacts function ids to `0..n` in id order and returns the old-id -> new-id map
    /// (`u32::MAX` for free slots). Used by writers; the surface itself keeps slab ids.
    #[must_use]
    pub fn compact_ids(&self) -> Vec<u32> {
        let mut map = vec![u32::MAX; self.basis.len()];
        let mut n = 0;
        for (i, b) in self.basis.iter().enumerate() {
            if b.is_some() {
                map[i] = n;
                n += 1;
            }
        }
        map
    }
}

#[cfg(test)]
mod tests {
    use super::super::element::interiors_meet;
    use super::super::knots::End;
    use super::super::refine::{RefineOptions, Strategy};
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn meets_closed(a: &[f64; 4], b: &[f64; 4]) -> bool {
        a[0] <= b[1] && b[0] <= a[1] && a[2] <= b[3] && b[2] <= a[3]
    }

    fn sorted(mut ids: Vec<u32>) -> Vec<u32> {
        ids.sort_unstable();
        ids.dedup();
        ids
    }

    /// Every query of the three indexes against a scan of the elements, functions and
    /// lines, for rectangles and points on the mesh's own knot values (so that most of
    /// them touch items on their boundary, as refinement's queries do) and between them.
    fn check_indexes(s: &LrSurface, rng: &mut ChaCha8Rng) {
        let mut us: Vec<f64> = s
            .elements
            .iter()
            .flat_map(|e| [e.rect[0], e.rect[1]])
            .collect();
        let mut vs: Vec<f64> = s
            .elements
            .iter()
            .flat_map(|e| [e.rect[2], e.rect[3]])
            .collect();
        for k in [&mut us, &mut vs] {
            k.sort_by(f64::total_cmp);
            k.dedup();
            let mids: Vec<f64> = k.windows(2).map(|w| 0.5 * w[0] + 0.5 * w[1]).collect();
            k.extend(mids);
        }
        let pick = |rng: &mut ChaCha8Rng, k: &[f64]| k[rng.random_range(0..k.len())];
        let elements: Vec<(u32, [f64; 4])> = (0..s.elements.len() as u32)
            .map(|e| (e, s.elements[e as usize].rect))
            .collect();
        let functions: Vec<(u32, [f64; 4])> = s.basis().map(|(i, b)| (i, b.support())).collect();
        let scan = |items: &[(u32, [f64; 4])], keep: &dyn Fn(&[f64; 4]) -> bool| -> Vec<u32> {
            items
                .iter()
                .filter(|(_, r)| keep(r))
                .map(|(i, _)| *i)
                .collect()
        };
        let mut queries: Vec<[f64; 4]> = Vec::new();
        queries.extend(elements.iter().map(|(_, r)| *r));
        queries.extend(functions.iter().map(|(_, r)| *r));
        for _ in 0..200 {
            let (a, b) = (pick(rng, &us), pick(rng, &us));
            let (c, d) = (pick(rng, &vs), pick(rng, &vs));
            queries.push([a.min(b), a.max(b), c.min(d), c.max(d)]);
        }
        for q in &queries {
            for (index, items) in [(&s.element_index, &elements), (&s.basis_index, &functions)] {
                let mut got = Vec::new();
                index.for_each_meeting(q, |i, _| got.push(i));
                assert_eq!(
                    sorted(got),
                    scan(items, &|r| meets_closed(r, q)),
                    "meeting {q:?}"
                );
                if !(q[0] < q[1] && q[2] < q[3]) {
                    continue;
                }
                let mut got = Vec::new();
                index.for_each_overlapping(q, |i, _| got.push(i));
                assert_eq!(
                    sorted(got),
                    scan(items, &|r| interiors_meet(r, q)),
                    "overlapping {q:?}"
                );
            }
        }
        let d = s.domain;
        for _ in 0..300 {
            let (u, v) = (pick(rng, &us), pick(rng, &vs));
            let half_open = |r: &[f64; 4]| {
                r[0] <= u
                    && (u < r[1] || (u == r[1] && r[1] == d[1]))
                    && r[2] <= v
                    && (v < r[3] || (v == r[3] && r[3] == d[3]))
            };
            let mut got = Vec::new();
            s.element_index.for_point(u, v, |i, r| {
                assert!(meets_closed(r, &[u, u, v, v]), "({u}, {v}): {r:?}");
                got.push(i);
            });
            let got = sorted(got);
            let want = scan(&elements, &|r| half_open(r));
            assert!(
                want.iter().all(|i| got.contains(i)),
                "({u}, {v}): {got:?} {want:?}"
            );
            assert_eq!(s.element_at(u, v), want.first().map(|&e| e as usize));
        }
        let lines: Vec<(u32, MeshLine)> = (0..s.lines.len() as u32)
            .filter_map(|i| s.lines[i as usize].map(|l| (i, l)))
            .collect();
        for dir in [Dir::U, Dir::V] {
            let k = if dir == Dir::U { &us } else { &vs };
            for _ in 0..100 {
                let (a, b) = (pick(rng, k), pick(rng, k));
                let mut got = Vec::new();
                s.line_index.for_each_between(dir, a, b, |i| got.push(i));
                let want: Vec<u32> = lines
                    .iter()
                    .filter(|(_, l)| l.const_dir == dir && a < l.value && l.value < b)
                    .map(|(i, _)| *i)
                    .collect();
                assert_eq!(sorted(got), want, "{dir} lines in ({a}, {b})");
                let got = sorted(s.line_index.at(dir, a).to_vec());
                let want: Vec<u32> = lines
                    .iter()
                    .filter(|(_, l)| l.const_dir == dir && l.value == a)
                    .map(|(i, _)| *i)
                    .collect();
                assert_eq!(got, want, "{dir} lines at {a}");
            }
        }
    }

    #[test]
    fn the_indexes_answer_as_scans_of_the_mesh_through_random_refinements() {
        for (order, strategy, multiplicity, seed) in [
            (3, Strategy::FullSpan, 1, 1),
            (4, Strategy::MinSpan, 1, 2),
            (2, Strategy::FullSpan, 2, 3),
        ] {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let k: Vec<f64> = std::iter::repeat_n(0.0, order)
                .chain((1..6).map(f64::from))
                .chain(std::iter::repeat_n(6.0, order))
                .collect();
            let n = (k.len() - order) * (k.len() - order);
            let mut s =
                LrSurface::from_tensor([order; 2], &k, &k, &vec![0.5; n], 1).expect("tensor");
            let opts = RefineOptions {
                strategy,
                multiplicity,
                ..RefineOptions::default()
            };
            for call in 0..40 {
                // Mostly near one corner, so the mesh is graded as in adaptive fitting.
                let ids: Vec<usize> = (0..3)
                    .map(|_| {
                        let e = rng.random_range(0..s.num_elements());
                        let r = s.elements[e].rect;
                        if r[0] < 2.0 || rng.random_range(0..4) == 0 {
                            e
                        } else {
                            0
                        }
                    })
                    .collect();
                s.refine_elements(&ids, &opts).expect("refine");
                if call % 8 == 7 {
                    check_indexes(&s, &mut rng);
                }
            }
            assert!(s.num_basis() > 300, "{}", s.num_basis());
        }
    }

    #[test]
    fn a_stale_support_list_is_not_reported_as_outside_the_domain() {
        let k = [0.0, 0.0, 1.0, 2.0, 2.0];
        let tensor = LrSurface::from_tensor([2, 2], &k, &k, &[1.0; 9], 1).expect("tensor");
        let outside = Err(EvalError::OutsideDomain { u: 3.0, v: 0.5 });

        // A support list naming a removed function.
        let mut s = tensor.clone();
        let id = s.elements[0].support[0];
        let _ = s.remove_function(id);
        let stale = EvalError::StaleSupport { element: 0 };
        assert_eq!(s.evaluate(0.5, 0.5), Err(stale));
        assert_eq!(s.basis_sum(0.5, 0.5), Err(stale));
        assert_eq!(s.evaluate(3.0, 0.5), outside);

        // A support list naming split functions whose ids now belong to their children.
        let mut s = tensor;
        s.insert_line_unchecked(MeshLine::const_u(0.5, 0.0, 2.0, 1));
        let element = s.element_at(0.25, 0.5).expect("inside");
        assert_eq!(
            s.evaluate(0.25, 0.5),
            Err(EvalError::StaleSupport { element })
        );
        assert_eq!(s.evaluate(3.0, 0.5), outside);
        s.refresh_supports();
        assert_eq!(s.basis_sum(0.25, 0.5), Ok(1.0));
    }

    #[test]
    fn more_than_order_equal_knots_at_either_end_are_refused() {
        let open = [0.0, 0.0, 1.0, 1.0];
        let coefs = vec![0.0; 6];
        let upper = LrSurface::from_tensor([2, 2], &[0.0, 0.0, 1.0, 1.0, 1.0], &open, &coefs, 1);
        assert_eq!(
            upper.err(),
            Some(BuildError::Knots {
                dir: 0,
                why: KnotProblem::EndMultiplicity(EndMultiplicity {
                    end: End::Upper,
                    found: 3,
                    allowed: 2,
                }),
            })
        );
        let lower = LrSurface::from_tensor([2, 2], &open, &[0.0, 0.0, 0.0, 1.0, 1.0], &coefs, 1);
        assert_eq!(
            lower.err(),
            Some(BuildError::Knots {
                dir: 1,
                why: KnotProblem::EndMultiplicity(EndMultiplicity {
                    end: End::Lower,
                    found: 3,
                    allowed: 2,
                }),
            })
        );
    }
}
