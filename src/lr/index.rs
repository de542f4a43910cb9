//! A quadtree over axis-aligned rectangles, so that finding the elements, functions or
//! mesh lines near a point or a rectangle costs about the logarithm of the mesh size
//! rather than a scan of it. Refinement touches a bounded neighbourhood per inserted
//! line; with this index its cost per call stays near constant as the surface grows.
//!
//! Items that cover a node's whole rectangle stay in that node (`cover`) instead of
//! being copied into every descendant, which keeps large coarse functions from being
//! duplicated all the way down a deeply refined corner.
//!
//! An item with an area is kept in the cells its interior meets, not every cell its
//! closed rectangle touches. Mesh elements and supports end on dyadic knots, as the
//! cells do, so most items touch a cell boundary; kept in the cells beyond it too,
//! they made a split copy so many items that cells stopped splitting and grew to
//! hundreds of elements. A closed query still finds every item it meets: the point
//! they share lies in a cell that the item's interior meets.

const LEAF_CAPACITY: usize = 12;
const MAX_DEPTH: u32 = 48;

#[derive(Clone, Debug)]
struct Node {
    rect: [f64; 4],
    depth: u32,
    /// Index of the first of four children (SW, SE, NW, NE), or `u32::MAX` for a leaf.
    child: u32,
    cover: Vec<(u32, [f64; 4])>,
    items: Vec<(u32, [f64; 4])>,
    /// Leaf size that triggers a split; doubled when a split would mostly duplicate
    /// items (many overlapping supports), so depth stays bounded.
    limit: usize,
}

/// The nodes still to visit in a depth-first walk. Depth is bounded by `MAX_DEPTH` and
/// each level leaves at most three siblings behind, so a fixed array holds any walk and
/// a query allocates nothing.
struct Stack {
    ids: [u32; 3 * MAX_DEPTH as usize + 8],
    top: usize,
}

impl Stack {
    #[inline]
    fn root() -> Self {
        Stack {
            ids: [0; 3 * MAX_DEPTH as usize + 8],
            top: 1,
        }
    }
    #[inline]
    fn pop(&mut self) -> Option<u32> {
        if self.top == 0 {
            return None;
        }
        self.top -= 1;
        Some(self.ids[self.top])
    }
    #[inline]
    fn push(&mut self, id: u32) {
        self.ids[self.top] = id;
        self.top += 1;
    }
    #[inline]
    fn push_children(&mut self, first: u32) {
        for c in first..first + 4 {
            self.push(c);
        }
    }
}

/// The quadtree. Ids are caller-chosen `u32`s; each id is stored with its rectangle.
#[derive(Clone, Debug)]
pub struct RectIndex {
    nodes: Vec<Node>,
}

#[inline]
fn meets_closed(a: &[f64; 4], b: &[f64; 4]) -> bool {
    a[0] <= b[1] && b[0] <= a[1] && a[2] <= b[3] && b[2] <= a[3]
}

/// Whether a cell holds the item `r`: its interior meets the cell's, or for an item
/// without area, its closed rectangle meets the cell.
#[inline]
fn holds(cell: &[f64; 4], r: &[f64; 4]) -> bool {
    if r[0] < r[1] && r[2] < r[3] {
        interiors_meet(cell, r)
    } else {
        meets_closed(cell, r)
    }
}

#[inline]
fn interiors_meet(a: &[f64; 4], b: &[f64; 4]) -> bool {
    a[0] < b[1] && b[0] < a[1] && a[2] < b[3] && b[2] < a[3]
}

#[inline]
fn covers(item: &[f64; 4], node: &[f64; 4]) -> bool {
    item[0] <= node[0] && item[1] >= node[1] && item[2] <= node[2] && item[3] >= node[3]
}

impl RectIndex {
    /// An empty index over `domain` (`[umin, umax, vmin, vmax]`).
    #[must_use]
    pub fn new(domain: [f64; 4]) -> Self {
        RectIndex {
            nodes: vec![Node {
                rect: domain,
                depth: 0,
                child: u32::MAX,
                cover: Vec::new(),
                items: Vec::new(),
                limit: LEAF_CAPACITY,
            }],
        }
    }

    /// Adds `id` with rectangle `r`.
    pub fn insert(&mut self, id: u32, r: [f64; 4]) {
        let mut stack = Stack::root();
        while let Some(ni) = stack.pop() {
            let ni = ni as usize;
            if !holds(&self.nodes[ni].rect, &r) {
                continue;
            }
            if covers(&r, &self.nodes[ni].rect) {
                self.nodes[ni].cover.push((id, r));
                continue;
            }
            if self.nodes[ni].child != u32::MAX {
                stack.push_children(self.nodes[ni].child);
                continue;
            }
            self.nodes[ni].items.push((id, r));
            if self.nodes[ni].items.len() > self.nodes[ni].limit && self.nodes[ni].depth < MAX_DEPTH
            {
                self.split(ni);
            }
        }
    }

    fn split(&mut self, ni: usize) {
        let [u0, u1, v0, v1] = self.nodes[ni].rect;
        let um = 0.5 * u0 + 0.5 * u1;
        let vm = 0.5 * v0 + 0.5 * v1;
        if !(u0 < um && um < u1 && v0 < vm && vm < v1) {
            return; // no room left in f64: stay a (large) leaf
        }
        let kids = [
            [u0, um, v0, vm],
            [um, u1, v0, vm],
            [u0, um, vm, v1],
            [um, u1, vm, v1],
        ];
        let n = self.nodes[ni].items.len();
        let copies: usize = self.nodes[ni]
            .items
            .iter()
            .map(|(_, r)| kids.iter().filter(|k| holds(k, r)).count())
            .sum();
        if 2 * copies > 3 * n {
            // Splitting would copy most items into most children: wait for more items.
            self.nodes[ni].limit = 2 * n;
            return;
        }
        let depth = self.nodes[ni].depth + 1;
        let first = self.nodes.len() as u32;
        for rect in kids {
            self.nodes.push(Node {
                rect,
                depth,
                child: u32::MAX,
                cover: Vec::new(),
                items: Vec::new(),
                limit: LEAF_CAPACITY,
            });
        }
        self.nodes[ni].child = first;
        let items = std::mem::take(&mut self.nodes[ni].items);
        for (id, r) in items {
            for c in first..first + 4 {
                let node = &mut self.nodes[c as usize];
                if !holds(&node.rect, &r) {
                    continue;
                }
                if covers(&r, &node.rect) {
                    node.cover.push((id, r));
                } else {
                    node.items.push((id, r));
                }
            }
        }
        // Children are not split recursively here: a child over capacity splits on its
        // next insertion, which keeps this call bounded.
    }

    /// Removes `id`, which must have been inserted with rectangle `r`.
    pub fn remove(&mut self, id: u32, r: [f64; 4]) {
        let mut stack = Stack::root();
        while let Some(ni) = stack.pop() {
            let node = &mut self.nodes[ni as usize];
            if !holds(&node.rect, &r) {
                continue;
            }
            if let Some(p) = node.cover.iter().position(|x| x.0 == id) {
                node.cover.swap_remove(p);
                continue;
            }
            if let Some(p) = node.items.iter().position(|x| x.0 == id) {
                node.items.swap_remove(p);
            }
            if node.child != u32::MAX {
                stack.push_children(node.child);
            }
        }
    }

    /// Calls `f(id, rect)` for items whose closed rectangle contains `(u, v)` (an item may
    /// be reported more than once): at least every item that contains it half-open,
    /// `[min, max)` in each direction, or closed at the upper end of the index's rectangle.
    /// Items that only touch the point from below may be missed: on a cell's split line
    /// the walk takes the upper side.
    pub fn for_point(&self, u: f64, v: f64, mut f: impl FnMut(u32, &[f64; 4])) {
        let p = [u, u, v, v];
        let mut ni = 0usize;
        loop {
            let node = &self.nodes[ni];
            for (id, r) in &node.cover {
                f(*id, r);
            }
            if node.child == u32::MAX {
                for (id, r) in &node.items {
                    if meets_closed(r, &p) {
                        f(*id, r);
                    }
                }
                return;
            }
            // On a split line, take the upper side: an item containing the point
            // half-open reaches above it, so its interior meets that side.
            let c = node.child as usize;
            let [_, um, _, vm] = [0.0, self.nodes[c].rect[1], 0.0, self.nodes[c].rect[3]];
            ni = c + usize::from(u >= um) + 2 * usize::from(v >= vm);
        }
    }

    /// Calls `f(id, rect)` for every item whose closed rectangle meets `q`; an item may be
    /// reported more than once (it sits in every leaf it meets). Nothing is allocated, so
    /// callers that only mark or test what they are given pay for the visit alone.
    #[inline]
    pub fn for_each_meeting(&self, q: &[f64; 4], f: impl FnMut(u32, &[f64; 4])) {
        self.visit(q, meets_closed, f);
    }

    /// Calls `f(id, rect)` for every item whose interior meets the interior of `q`, which
    /// must have an area (an item may be reported more than once). For the elements
    /// under a support this skips the ring of elements that only touch its boundary, and
    /// the cells beyond it.
    #[inline]
    pub fn for_each_overlapping(&self, q: &[f64; 4], f: impl FnMut(u32, &[f64; 4])) {
        debug_assert!(q[0] < q[1] && q[2] < q[3], "{q:?} has no area");
        self.visit(q, interiors_meet, f);
    }

    /// The walk of both: the cells and items `meets(rect, q)` accepts. An item covering a
    /// cell the walk enters meets `q` as the cell does, so it is reported untested.
    #[inline]
    fn visit(
        &self,
        q: &[f64; 4],
        meets: impl Fn(&[f64; 4], &[f64; 4]) -> bool,
        mut f: impl FnMut(u32, &[f64; 4]),
    ) {
        if !meets(&self.nodes[0].rect, q) {
            return;
        }
        let mut stack = Stack::root();
        while let Some(ni) = stack.pop() {
            let node = &self.nodes[ni as usize];
            for (id, r) in &node.cover {
                f(*id, r);
            }
            for (id, r) in &node.items {
                if meets(r, q) {
                    f(*id, r);
                }
            }
            if node.child != u32::MAX {
                for c in node.child..node.child + 4 {
                    if meets(&self.nodes[c as usize].rect, q) {
                        stack.push(c);
                    }
                }
            }
        }
    }

    /// The sorted, de-duplicated ids of items whose closed rectangle meets `q`.
    #[must_use]
    pub fn query(&self, q: &[f64; 4]) -> Vec<u32> {
        let mut out = Vec::new();
        self.query_into(q, &mut out);
        out
    }

    /// [`Self::query`] into a caller's buffer (cleared first), to reuse its allocation.
    pub fn query_into(&self, q: &[f64; 4], out: &mut Vec<u32>) {
        out.clear();
        self.for_each_meeting(q, |id, _| out.push(id));
        out.sort_unstable();
        out.dedup();
    }
}
