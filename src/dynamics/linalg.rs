//! Small allocation-free linear algebra kernels: band matrices with an LU without
//! pivoting (for the Newmark effective stiffness, whose symmetric part is positive
//! definite), and a small dense LU with partial pivoting for the Newton systems on the
//! mesh deflections.

use nalgebra::DMatrix;

/// Lower and upper bandwidth of the non-zero pattern of `a`.
pub(crate) fn bandwidth(a: &DMatrix<f64>) -> (usize, usize) {
    let (mut kl, mut ku) = (0, 0);
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if a[(i, j)] != 0.0 {
                if i > j {
                    kl = kl.max(i - j);
                } else {
                    ku = ku.max(j - i);
                }
            }
        }
    }
    (kl, ku)
}

/// Reverse Cuthill-McKee ordering of the symmetrised non-zero pattern of `a`:
/// `perm[k]` is the original index of the `k`-th unknown in the new order. Each
/// connected component starts from a pseudo-peripheral vertex (repeated breadth-first
/// searches from a vertex of least degree, George and Liu 1981, sec. 4.3); vertices
/// are visited breadth first, neighbours by increasing degree (Cuthill and McKee
/// 1969), and the whole order is reversed (George 1971), which keeps the bandwidth
/// and reduces the envelope.
pub(crate) fn reverse_cuthill_mckee(a: &DMatrix<f64>) -> Vec<usize> {
    let n = a.nrows();
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
    for j in 0..n {
        for i in 0..n {
            if i != j && (a[(i, j)] != 0.0 || a[(j, i)] != 0.0) {
                adj[j].push(i);
            }
        }
    }
    let deg: Vec<usize> = adj.iter().map(Vec::len).collect();
    for l in &mut adj {
        l.sort_by_key(|&v| (deg[v], v));
    }
    let mut order = Vec::with_capacity(n);
    let mut placed = vec![false; n];
    let mut level = vec![usize::MAX; n];
    // Breadth-first levels from `s` within the unplaced vertices: (last level, depth).
    let bfs = |s: usize, placed: &[bool], level: &mut [usize]| -> (Vec<usize>, usize) {
        let mut seen = vec![s];
        level[s] = 0;
        let mut head = 0;
        while head < seen.len() {
            let v = seen[head];
            head += 1;
            for &w in &adj[v] {
                if !placed[w] && level[w] == usize::MAX {
                    level[w] = level[v] + 1;
                    seen.push(w);
                }
            }
        }
        let depth = seen.iter().map(|&v| level[v]).max().unwrap_or(0);
        let last: Vec<usize> = seen
            .iter()
            .copied()
            .filter(|&v| level[v] == depth)
            .collect();
        for &v in &seen {
            level[v] = usize::MAX;
        }
        (last, depth)
    };
    while order.len() < n {
        let mut s = (0..n)
            .filter(|&v| !placed[v])
            .min_by_key(|&v| (deg[v], v))
            .unwrap_or(0);
        let (mut last, mut depth) = bfs(s, &placed, &mut level);
        for _ in 0..8 {
            let Some(&c) = last.iter().min_by_key(|&&v| (deg[v], v)) else {
                break;
            };
            let (l2, d2) = bfs(c, &placed, &mut level);
            if d2 <= depth {
                break;
            }
            s = c;
            last = l2;
            depth = d2;
        }
        let start = order.len();
        order.push(s);
        placed[s] = true;
        let mut head = start;
        while head < order.len() {
            let v = order[head];
            head += 1;
            for &w in &adj[v] {
                if !placed[w] {
                    placed[w] = true;
                    order.push(w);
                }
            }
        }
    }
    order.reverse();
    order
}

/// `P^T A P` for the ordering `perm` (`b[(i, j)] = a[(perm[i], perm[j])]`).
pub(crate) fn permuted(a: &DMatrix<f64>, perm: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(perm[i], perm[j])])
}

/// A square band matrix stored by columns (LAPACK-style): column `j` holds rows
/// `j - ku ..= j + kl` contiguously, so products and the triangular solves run as
/// column `axpy`s (vectorisable, no reduction chains).
#[derive(Debug, Clone)]
pub(crate) struct Band {
    n: usize,
    kl: usize,
    ku: usize,
    w: usize,
    data: Vec<f64>,
    /// Reciprocal pivots after [`Band::factor`] (a multiply instead of a divide on the
    /// back substitution's dependency chain).
    inv_diag: Vec<f64>,
}

impl Band {
    pub(crate) fn from_dense(a: &DMatrix<f64>, kl: usize, ku: usize) -> Self {
        let n = a.nrows();
        let w = kl + ku + 1;
        let mut data = vec![0.0; n * w];
        for j in 0..n {
            let i0 = j.saturating_sub(ku);
            let i1 = (j + kl + 1).min(n);
            for i in i0..i1 {
                data[j * w + i + ku - j] = a[(i, j)];
            }
        }
        Self {
            n,
            kl,
            ku,
            w,
            data,
            inv_diag: Vec::new(),
        }
    }

    pub(crate) fn bandwidths(&self) -> (usize, usize) {
        (self.kl, self.ku)
    }

    /// `y += A x` (the reference for [`BandRows`]).
    #[cfg(test)]
    pub(crate) fn mul_add(&self, x: &[f64], y: &mut [f64]) {
        let (n, kl, ku, w) = (self.n, self.kl, self.ku, self.w);
        for (j, &xj) in x.iter().enumerate().take(n) {
            if xj == 0.0 {
                continue;
            }
            let i0 = j.saturating_sub(ku);
            let i1 = (j + kl + 1).min(n);
            let col = &self.data[j * w + i0 + ku - j..j * w + i1 + ku - j];
            for (yi, a) in y[i0..i1].iter_mut().zip(col) {
                *yi += a * xj;
            }
        }
    }

    /// In-place LU without pivoting; `false` when a pivot is tiny compared with its
    /// column, in which case the caller falls back to a pivoting dense LU.
    pub(crate) fn factor(&mut self) -> bool {
        let (n, kl, ku, w) = (self.n, self.kl, self.ku, self.w);
        for k in 0..n {
            let piv = self.data[k * w + ku];
            let col_max = self.data[k * w..k * w + w]
                .iter()
                .fold(0.0f64, |m, x| m.max(x.abs()));
            if !piv.is_finite() || piv.abs() <= 1e-13 * col_max {
                return false;
            }
            if k == 0 {
                self.inv_diag = vec![0.0; n];
            }
            self.inv_diag[k] = 1.0 / piv;
            let i1 = (k + kl + 1).min(n);
            let len = i1 - k - 1;
            for x in &mut self.data[k * w + ku + 1..k * w + ku + 1 + len] {
                *x /= piv;
            }
            let j1 = (k + ku + 1).min(n);
            for j in k + 1..j1 {
                let (left, right) = self.data.split_at_mut(j * w);
                let lcol = &left[k * w + ku + 1..k * w + ku + 1 + len];
                let base = k + ku - j; // position of row k in column j
                let akj = right[base];
                if akj != 0.0 {
                    for (x, l) in right[base + 1..base + 1 + len].iter_mut().zip(lcol) {
                        *x -= l * akj;
                    }
                }
            }
        }
        true
    }

    /// Solves `A x = b` in place after [`Band::factor`].
    #[inline]
    pub(crate) fn solve(&self, b: &mut [f64]) {
        let (n, kl, ku, w) = (self.n, self.kl, self.ku, self.w);
        for j in 0..n {
            let xj = b[j];
            if xj == 0.0 {
                continue;
            }
            let i1 = (j + kl + 1).min(n);
            let col = &self.data[j * w + ku + 1..j * w + ku + 1 + (i1 - j - 1)];
            for (bi, l) in b[j + 1..i1].iter_mut().zip(col) {
                *bi -= l * xj;
            }
        }
        for j in (0..n).rev() {
            let xj = b[j] * self.inv_diag[j];
            b[j] = xj;
            if xj == 0.0 {
                continue;
            }
            let i0 = j.saturating_sub(ku);
            let col = &self.data[j * w + i0 + ku - j..j * w + ku];
            for (bi, u) in b[i0..j].iter_mut().zip(col) {
                *bi -= u * xj;
            }
        }
    }
}

/// A row-compressed matrix: row `k` holds the non-zeros `value[start[k]..start[k + 1]]`
/// at columns `index[..]` (the caller's numbering), in the order they are accumulated.
#[derive(Debug, Clone, Default)]
struct Rows {
    start: Vec<u32>,
    index: Vec<u32>,
    value: Vec<f64>,
}

impl Rows {
    fn push_row(&mut self, entries: impl Iterator<Item = (u32, f64)>) {
        if self.start.is_empty() {
            self.start.push(0);
        }
        for (j, a) in entries {
            if a != 0.0 {
                self.index.push(j);
                self.value.push(a);
            }
        }
        self.start.push(self.index.len() as u32);
    }

    /// `s + a_k1 x_1 + a_k2 x_2 + ...`, left to right in storage order.
    #[inline(always)]
    fn dot(&self, k: usize, x: &[f64], mut s: f64) -> f64 {
        let (a, b) = (self.start[k] as usize, self.start[k + 1] as usize);
        for (&j, &v) in self.index[a..b].iter().zip(&self.value[a..b]) {
            s += v * x[j as usize];
        }
        s
    }

    /// `s - a_k1 x_1 - a_k2 x_2 - ...`, left to right in storage order.
    #[inline(always)]
    fn dot_sub(&self, k: usize, x: &[f64], mut s: f64) -> f64 {
        let (a, b) = (self.start[k] as usize, self.start[k + 1] as usize);
        for (&j, &v) in self.index[a..b].iter().zip(&self.value[a..b]) {
            s -= v * x[j as usize];
        }
        s
    }
}

/// Groups of four rows with their entries interleaved (entry `e` of the four rows side by
/// side), the shorter rows padded at their end with zero terms at index 0.
#[derive(Debug, Clone, Default)]
struct Interleaved4 {
    start: Vec<u32>,
    index: Vec<u32>,
    value: Vec<f64>,
}

impl Interleaved4 {
    fn push_group(&mut self, rows: [&[(u32, f64)]; 4]) {
        if self.start.is_empty() {
            self.start.push(0);
        }
        let len = rows.iter().map(|r| r.len()).max().unwrap_or(0);
        for e in 0..len {
            for r in &rows {
                let (j, a) = r.get(e).copied().unwrap_or((0, 0.0));
                self.index.push(j);
                self.value.push(a);
            }
        }
        self.start.push(self.index.len() as u32);
    }

    /// `s[r] += a x[j]` over group `g`'s terms, in order.
    #[inline(always)]
    fn accumulate(&self, g: usize, x: &[f64], s: &mut [f64; 4]) {
        let (a, b) = (self.start[g] as usize, self.start[g + 1] as usize);
        for (ic, vc) in self.index[a..b]
            .chunks_exact(4)
            .zip(self.value[a..b].chunks_exact(4))
        {
            s[0] += vc[0] * x[ic[0] as usize];
            s[1] += vc[1] * x[ic[1] as usize];
            s[2] += vc[2] * x[ic[2] as usize];
            s[3] += vc[3] * x[ic[3] as usize];
        }
    }
}

/// Independent rows (`x[target] += row . t`) in groups of four, each group's entries
/// interleaved (`entry e` of its four rows side by side) and the shorter rows padded at
/// their end with zero terms: one loop runs four addition chains at once and exits once
/// per group, where one row at a time waits on its own chain and mispredicts its exit.
/// Each row still adds its terms in its own order (a zero term leaves a finite sum as it
/// is), so the sums are those of [`Rows::dot`].
#[derive(Debug, Clone, Default)]
struct RowGroups {
    target: Vec<[u32; 4]>,
    groups: Interleaved4,
    /// The `n % 4` rows left over, one by one, with their targets.
    tail: Rows,
    tail_target: Vec<u32>,
}

impl RowGroups {
    /// From rows `(target, entries)`; grouped by length (padding the least).
    fn new(mut rows: Vec<(u32, Vec<(u32, f64)>)>) -> Self {
        rows.sort_by_key(|(t, e)| (e.len(), *t));
        let mut g = RowGroups::default();
        let full = rows.len() / 4 * 4;
        for group in rows[..full].chunks_exact(4) {
            g.groups
                .push_group([&group[0].1, &group[1].1, &group[2].1, &group[3].1]);
            g.target
                .push([group[0].0, group[1].0, group[2].0, group[3].0]);
        }
        for (t, entries) in &rows[full..] {
            g.tail.push_row(entries.iter().copied());
            g.tail_target.push(*t);
        }
        g
    }

    fn terms(&self) -> usize {
        self.groups.value.len() + self.tail.value.len()
    }

    /// `x[target] += row . t` for every row.
    #[inline]
    fn mul_add(&self, t: &[f64], x: &mut [f64]) {
        for (gi, tg) in self.target.iter().enumerate() {
            let mut s = tg.map(|i| x[i as usize]);
            self.groups.accumulate(gi, t, &mut s);
            for (r, &i) in tg.iter().enumerate() {
                x[i as usize] = s[r];
            }
        }
        for (k, &i) in self.tail_target.iter().enumerate() {
            x[i as usize] = self.tail.dot(k, t, x[i as usize]);
        }
    }
}

/// A triangular substitution `x_p = d_p (x_p - sum_q a_pq x_q)` over rows `p` in their
/// processing order, each row's terms ordered by the processing order of `q` (all
/// before `p`). Rows go in groups of four consecutive ones: the terms on rows before the
/// group (most of them) run interleaved, four chains in one loop, padded at their end
/// with zero terms; then the terms within the group, a dense 4 x 4 strict lower block
/// with zeros where a row has no term, row after row. Every row still subtracts its
/// terms in its own order with zero terms added (which leave a finite sum as it is),
/// so the results are those of one row at a time, bit for bit.
#[derive(Debug, Clone, Default)]
struct TriangularGroups {
    /// Per group: the caller's index of each row, its scale `d` (`None`: 1).
    target: Vec<[u32; 4]>,
    scale: Vec<[f64; 4]>,
    /// The terms on rows before each group, negated: `s + (-a) x` is `s - a x` exactly.
    outer: Interleaved4,
    /// Per group, `inner[r][c]`: the term of row `r` on row `c < r` of the group.
    inner: Vec<[[f64; 4]; 4]>,
    /// The rows after the last whole group, one by one.
    tail: Rows,
    tail_target: Vec<u32>,
    tail_scale: Vec<f64>,
    scaled: bool,
}

/// A row of a [`TriangularGroups`] in processing order: the caller's index of the row,
/// its scale, and its terms `(processing row, caller's index, value)`.
type TriangularRow = (u32, f64, Vec<(usize, u32, f64)>);

impl TriangularGroups {
    /// From the rows in processing order: `(target, scale, terms)`, each term `(row p of
    /// the processing order, caller's index, value)`, ordered by `p`.
    fn new(rows: &[TriangularRow], scaled: bool) -> Self {
        let mut g = TriangularGroups {
            scaled,
            ..Default::default()
        };
        let full = rows.len() / 4 * 4;
        for (gi, group) in rows[..full].chunks_exact(4).enumerate() {
            let p0 = 4 * gi;
            let outer: Vec<Vec<(u32, f64)>> = group
                .iter()
                .map(|(_, _, t)| {
                    t.iter()
                        .filter(|(p, _, _)| *p < p0)
                        .map(|&(_, j, a)| (j, -a))
                        .collect()
                })
                .collect();
            g.outer
                .push_group([&outer[0], &outer[1], &outer[2], &outer[3]]);
            let mut inner = [[0.0; 4]; 4];
            for (r, (_, _, t)) in group.iter().enumerate() {
                for &(p, _, a) in t.iter().filter(|(p, _, _)| *p >= p0) {
                    inner[r][p - p0] = a;
                }
            }
            g.inner.push(inner);
            g.target
                .push([group[0].0, group[1].0, group[2].0, group[3].0]);
            g.scale
                .push([group[0].1, group[1].1, group[2].1, group[3].1]);
        }
        for (t, d, terms) in &rows[full..] {
            g.tail.push_row(terms.iter().map(|&(_, j, a)| (j, a)));
            g.tail_target.push(*t);
            g.tail_scale.push(*d);
        }
        g
    }

    fn terms(&self) -> usize {
        self.outer.value.len() + 10 * self.inner.len() + self.tail.value.len()
    }

    #[inline]
    fn solve(&self, x: &mut [f64]) {
        let scaled = self.scaled;
        let fin = |s: f64, d: f64| if scaled { s * d } else { s };
        for (gi, tg) in self.target.iter().enumerate() {
            let mut s = tg.map(|i| x[i as usize]);
            self.outer.accumulate(gi, x, &mut s);
            let (inner, d) = (&self.inner[gi], &self.scale[gi]);
            let y0 = fin(s[0], d[0]);
            let y1 = fin(s[1] - inner[1][0] * y0, d[1]);
            let y2 = fin(s[2] - inner[2][0] * y0 - inner[2][1] * y1, d[2]);
            let y3 = fin(
                s[3] - inner[3][0] * y0 - inner[3][1] * y1 - inner[3][2] * y2,
                d[3],
            );
            x[tg[0] as usize] = y0;
            x[tg[1] as usize] = y1;
            x[tg[2] as usize] = y2;
            x[tg[3] as usize] = y3;
        }
        for (k, &i) in self.tail_target.iter().enumerate() {
            let s = self.tail.dot_sub(k, x, x[i as usize]);
            x[i as usize] = fin(s, self.tail_scale[k]);
        }
    }
}

/// Newmark's linear step on the non-zeros of its band matrices: `x = K^-1 (b + M t1 + C t2)`
/// with `K` factorised by [`Band::factor`] in a band order `perm` (`perm[k]`: the caller's
/// index of unknown `k`), and `M`, `C` in the same order.
///
/// Row by row and in the caller's order: row `k` of each matrix keeps its non-zeros with
/// the caller's indices, in the order the band kernels visit them (columns ascending for
/// the products and the forward substitution, descending for the back substitution). Each
/// result is then accumulated in a register through exactly the additions of
/// [`Band::mul_add`] and [`Band::solve`] (the column kernels add a row's terms in the same
/// column order), so the results agree bit for bit with the band path, with only the
/// non-zeros visited (a shaft's axial, torsional and bending sets couple through few DOF,
/// so the bands are half empty) and no permutation copies. The rows run in groups of
/// four ([`RowGroups`], [`TriangularGroups`]) so that four addition chains overlap.
/// Measured on the split-torque model (198 DOF, docs/performance.md): band kernels
/// 10.8 us per Newmark step, rows one by one 7.8 (M and C in separate loops) and 6.7
/// (one loop), grouped products 6.55, grouped substitutions 6.15.
#[derive(Debug, Clone)]
pub(crate) struct BandRows {
    /// Row `k` of `M` (indices into `t1`), then row `k` of `C` (indices `n +` into `t2`).
    mc: RowGroups,
    lower: TriangularGroups,
    upper: TriangularGroups,
}

impl BandRows {
    /// From `khat` after [`Band::factor`], and `m`, `c` in the same band order.
    pub(crate) fn new(khat: &Band, m: &Band, c: &Band, perm: Option<&[usize]>) -> Self {
        let n = khat.n;
        let orig = |k: usize| perm.map_or(k, |p| p[k]) as u32;
        let entry = |b: &Band, i: usize, j: usize| -> f64 {
            if j + b.kl < i || i + b.ku < j {
                0.0
            } else {
                b.data[j * b.w + i + b.ku - j]
            }
        };
        let mut mc_rows = Vec::with_capacity(n);
        let nz = |(p, j, a): (usize, u32, f64)| (a != 0.0).then_some((p, j, a));
        // Forward: rows k ascending, terms on columns j < k ascending. Back: rows k
        // descending (processing row n - 1 - k), terms on j > k descending.
        let lower_rows: Vec<TriangularRow> = (0..n)
            .map(|k| {
                let t = (0..k).filter_map(|j| nz((j, orig(j), entry(khat, k, j))));
                (orig(k), 1.0, t.collect())
            })
            .collect();
        let upper_rows: Vec<TriangularRow> = (0..n)
            .rev()
            .map(|k| {
                let t = (k + 1..n)
                    .rev()
                    .filter_map(|j| nz((n - 1 - j, orig(j), entry(khat, k, j))));
                (orig(k), khat.inv_diag[k], t.collect())
            })
            .collect();
        for k in 0..n {
            let m_row = (0..n).map(|j| (orig(j), entry(m, k, j)));
            let c_row = (0..n).map(|j| (n as u32 + orig(j), entry(c, k, j)));
            let row: Vec<(u32, f64)> = m_row.chain(c_row).filter(|(_, a)| *a != 0.0).collect();
            mc_rows.push((orig(k), row));
        }
        Self {
            mc: RowGroups::new(mc_rows),
            lower: TriangularGroups::new(&lower_rows, false),
            upper: TriangularGroups::new(&upper_rows, true),
        }
    }

    /// Multiply-adds of one [`BandRows::solve_with`] (the stored terms, padding included).
    pub(crate) fn terms(&self) -> usize {
        self.mc.terms() + self.lower.terms() + self.upper.terms()
    }

    /// `x <- K^-1 (x + M t1 + C t2)` in place, all in the caller's order; `t12` holds
    /// `t1` then `t2`.
    #[inline]
    pub(crate) fn solve_with(&self, t12: &[f64], x: &mut [f64]) {
        // The products first: their rows are independent, so the processor overlaps
        // their addition chains (fused with the forward substitution they would wait on
        // its chain).
        self.mc.mul_add(t12, x);
        self.lower.solve(x);
        self.upper.solve(x);
    }
}

/// The connected components of the symmetrised non-zero pattern of `a`, each as its
/// indices in ascending order, components ordered by their smallest index.
pub(crate) fn components(a: &DMatrix<f64>) -> Vec<Vec<usize>> {
    let n = a.nrows();
    let mut part = vec![usize::MAX; n];
    let mut out: Vec<Vec<usize>> = Vec::new();
    for seed in 0..n {
        if part[seed] != usize::MAX {
            continue;
        }
        let id = out.len();
        part[seed] = id;
        let mut members = vec![seed];
        let mut k = 0;
        while k < members.len() {
            let i = members[k];
            k += 1;
            for j in 0..n {
                if part[j] == usize::MAX && (a[(i, j)] != 0.0 || a[(j, i)] != 0.0) {
                    part[j] = id;
                    members.push(j);
                }
            }
        }
        members.sort_unstable();
        out.push(members);
    }
    out
}

/// One independent part of a [`Blocks`]: its unknowns (the caller's indices) and
/// `K_p^-1 [M_p C_p]`, column-major, `n_p x 2 n_p`.
#[derive(Debug, Clone)]
struct BlockPart {
    index: Vec<u32>,
    kinv_mc: Vec<f64>,
    lu: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
}

/// Newmark's linear step on a linear part that splits into independent parts (the
/// shafts of a geared system without its meshes, and within a straight shaft its axial,
/// torsional and bending sets): `x += K^-1 (M t1 + C t2)` as one dense product
/// `K_p^-1 [M_p C_p]` per part, precomputed. Where the band rows ([`BandRows`]) run
/// two triangular substitutions, each a chain of dependent row sums through gathered
/// entries, this is a column-major product over contiguous columns with no dependency
/// between rows, four columns per pass (vectorised); it does about as many
/// multiply-adds as the band rows on paper 000's model (docs/performance.md, issue 16).
/// Its sums are in another order than the band path's, so results agree with it to
/// round-off, not bit for bit.
#[derive(Debug, Clone)]
pub(crate) struct Blocks {
    parts: Vec<BlockPart>,
    /// The largest part (the length of the work buffer [`Blocks::mul_add`] needs).
    largest: usize,
    /// Whether the processor has AVX: detected once here, not on every step.
    avx: bool,
}

impl Blocks {
    /// From `khat` (the effective stiffness), `m`, `c` (the caller's order) and the parts
    /// from [`components`] of their pattern; `None` when a part's `khat` is singular.
    pub(crate) fn new(
        khat: &DMatrix<f64>,
        m: &DMatrix<f64>,
        c: &DMatrix<f64>,
        parts: &[Vec<usize>],
    ) -> Option<Self> {
        let mut out = Vec::with_capacity(parts.len());
        for idx in parts {
            let np = idx.len();
            let sub = |a: &DMatrix<f64>| DMatrix::from_fn(np, np, |r, s| a[(idx[r], idx[s])]);
            let lu = sub(khat).lu();
            if !lu.is_invertible() {
                return None;
            }
            let mut mc = DMatrix::zeros(np, 2 * np);
            mc.columns_mut(0, np).copy_from(&sub(m));
            mc.columns_mut(np, np).copy_from(&sub(c));
            let kinv_mc = lu.solve(&mc)?;
            if kinv_mc.iter().any(|x| !x.is_finite()) {
                return None;
            }
            out.push(BlockPart {
                index: idx.iter().map(|&i| i as u32).collect(),
                kinv_mc: kinv_mc.as_slice().to_vec(),
                lu,
            });
        }
        let largest = parts.iter().map(Vec::len).max().unwrap_or(0);
        #[cfg(target_arch = "x86_64")]
        let avx = std::arch::is_x86_feature_detected!("avx");
        #[cfg(not(target_arch = "x86_64"))]
        let avx = false;
        Some(Self {
            parts: out,
            largest,
            avx,
        })
    }

    /// The length of the work buffer [`Blocks::mul_add`] needs.
    pub(crate) fn work_len(&self) -> usize {
        self.largest
    }

    /// The number of unknowns of each part.
    pub(crate) fn sizes(&self) -> Vec<usize> {
        self.parts.iter().map(|p| p.index.len()).collect()
    }

    /// `x += K^-1 (M t1 + C t2)`, all in the caller's order; `t12` holds `t1` then `t2`
    /// (length `2 n`), `work` at least [`Blocks::work_len`] long.
    ///
    /// On a processor with AVX the same loops run compiled for it (four lanes instead of
    /// two): the same multiplications and additions in the same order (Rust never fuses
    /// them into FMA), so the results are the same bits with or without it.
    #[inline]
    pub(crate) fn mul_add(&self, t12: &[f64], x: &mut [f64], work: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        {
            if self.avx {
                // SAFETY: the processor has AVX (detected in `Blocks::new`).
                unsafe { self.mul_add_avx(t12, x, work) };
                return;
            }
        }
        self.mul_add_portable(t12, x, work);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn mul_add_avx(&self, t12: &[f64], x: &mut [f64], work: &mut [f64]) {
        self.mul_add_portable(t12, x, work);
    }

    #[inline(always)]
    fn mul_add_portable(&self, t12: &[f64], x: &mut [f64], work: &mut [f64]) {
        let n = x.len();
        for p in &self.parts {
            let np = p.index.len();
            let y = &mut work[..np];
            y.fill(0.0);
            let input = |j: usize| {
                if j < np {
                    t12[p.index[j] as usize]
                } else {
                    t12[n + p.index[j - np] as usize]
                }
            };
            let mut cols = p.kinv_mc.chunks_exact(4 * np);
            let mut j = 0;
            for four in cols.by_ref() {
                let (c0, rest) = four.split_at(np);
                let (c1, rest) = rest.split_at(np);
                let (c2, c3) = rest.split_at(np);
                let (x0, x1, x2, x3) = (input(j), input(j + 1), input(j + 2), input(j + 3));
                for ((((yr, a0), a1), a2), a3) in y.iter_mut().zip(c0).zip(c1).zip(c2).zip(c3) {
                    *yr += a0 * x0 + a1 * x1 + a2 * x2 + a3 * x3;
                }
                j += 4;
            }
            for col in cols.remainder().chunks_exact(np) {
                let xj = input(j);
                for (yr, a) in y.iter_mut().zip(col) {
                    *yr += a * xj;
                }
                j += 1;
            }
            for (&i, &yr) in p.index.iter().zip(y.iter()) {
                x[i as usize] += yr;
            }
        }
    }

    /// `b <- K^-1 b` part by part (set-up only: allocates).
    pub(crate) fn solve(&self, b: &mut [f64]) {
        for p in &self.parts {
            let mut x = nalgebra::DVector::from_iterator(
                p.index.len(),
                p.index.iter().map(|&i| b[i as usize]),
            );
            p.lu.solve_mut(&mut x);
            for (&i, &v) in p.index.iter().zip(x.iter()) {
                b[i as usize] = v;
            }
        }
    }
}

/// Dense LU with partial pivoting on a preallocated `m x m` row-major buffer.
#[derive(Debug, Clone)]
pub(crate) struct SmallLu {
    m: usize,
    pub(crate) a: Vec<f64>,
    piv: Vec<usize>,
}

impl SmallLu {
    pub(crate) fn new(m: usize) -> Self {
        Self {
            m,
            a: vec![0.0; m * m],
            piv: vec![0; m],
        }
    }

    /// Factorises the matrix written into `self.a`; `false` if singular.
    pub(crate) fn factor(&mut self) -> bool {
        let m = self.m;
        for k in 0..m {
            let mut p = k;
            let mut best = self.a[k * m + k].abs();
            for i in k + 1..m {
                let v = self.a[i * m + k].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if !best.is_finite() || best <= 0.0 {
                return false;
            }
            self.piv[k] = p;
            if p != k {
                for j in 0..m {
                    self.a.swap(k * m + j, p * m + j);
                }
            }
            let d = self.a[k * m + k];
            for i in k + 1..m {
                let l = self.a[i * m + k] / d;
                self.a[i * m + k] = l;
                if l != 0.0 {
                    for j in k + 1..m {
                        self.a[i * m + j] -= l * self.a[k * m + j];
                    }
                }
            }
        }
        true
    }

    /// Solves in place after [`SmallLu::factor`]. Each row's sum is taken term by term
    /// in column order (a fold, not a `sum()`), so the rounding is that of the loop
    /// `s -= a[i][j] * b[j]` the band kernels use.
    pub(crate) fn solve(&self, b: &mut [f64]) {
        let m = self.m;
        if m == 0 {
            return;
        }
        for (k, &p) in self.piv.iter().enumerate().take(m) {
            b.swap(k, p);
        }
        for (i, row) in self.a.chunks_exact(m).enumerate().take(m) {
            let (solved, rest) = b.split_at_mut(i);
            rest[0] = row[..i]
                .iter()
                .zip(solved.iter())
                .fold(rest[0], |s, (a, x)| s - a * x);
        }
        for (i, row) in self.a.chunks_exact(m).enumerate().take(m).rev() {
            let (head, solved) = b.split_at_mut(i + 1);
            let s = row[i + 1..]
                .iter()
                .zip(solved.iter())
                .fold(head[i], |s, (a, x)| s - a * x);
            head[i] = s / row[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    #[test]
    fn rcm_narrows_a_scrambled_chain() {
        // A path graph 0-1-...-19 numbered by a stride permutation: wide band, RCM
        // recovers bandwidth 1.
        let n = 20;
        let label = |k: usize| (k * 7) % n;
        let mut a = DMatrix::zeros(n, n);
        for k in 0..n {
            a[(label(k), label(k))] = 2.0;
            if k + 1 < n {
                a[(label(k), label(k + 1))] = -1.0;
                a[(label(k + 1), label(k))] = -1.0;
            }
        }
        assert!(bandwidth(&a).0 > 5);
        let p = reverse_cuthill_mckee(&a);
        let mut sorted = p.clone();
        sorted.sort();
        assert_eq!(sorted, (0..n).collect::<Vec<_>>());
        assert_eq!(bandwidth(&permuted(&a, &p)), (1, 1));
    }

    #[test]
    fn band_lu_solves_like_dense() {
        let n = 9;
        let a = DMatrix::from_fn(n, n, |i, j| {
            let d = i as i64 - j as i64;
            if d == 0 {
                6.0 + i as f64
            } else if (-2..=1).contains(&d) {
                1.0 / (1.0 + (i + 2 * j) as f64)
            } else {
                0.0
            }
        });
        let (kl, ku) = bandwidth(&a);
        assert_eq!((kl, ku), (1, 2));
        let x = DVector::from_fn(n, |i, _| (i as f64).sin() + 0.5);
        let b = &a * &x;
        let band = Band::from_dense(&a, kl, ku);
        let mut y = vec![0.0; n];
        band.mul_add(x.as_slice(), &mut y);
        for i in 0..n {
            assert!((y[i] - b[i]).abs() < 1e-14);
        }
        let mut f = band.clone();
        assert!(f.factor());
        let mut s = b.as_slice().to_vec();
        f.solve(&mut s);
        for i in 0..n {
            assert!((s[i] - x[i]).abs() < 1e-13, "{} vs {}", s[i], x[i]);
        }
    }

    /// A band matrix, sparse inside, with a non-symmetric part (like `K + a0 M + a1 C`
    /// with a gyroscopic `C`), numbered by a scrambling permutation.
    fn scrambled_sparse_band(n: usize, seed: u64) -> DMatrix<f64> {
        let mut x = seed;
        let mut rnd = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x % 1000) as f64 / 1000.0
        };
        DMatrix::from_fn(n, n, |i, j| {
            let d = i.abs_diff(j);
            if i == j {
                20.0 + rnd()
            } else if d <= 5 && (i * 7 + j * 3) % 3 != 0 {
                rnd() - 0.5 + if i < j { 0.3 } else { -0.3 }
            } else {
                0.0
            }
        })
    }

    #[test]
    fn band_rows_match_the_band_kernels_bit_for_bit() {
        // BandRows promises the band kernels' results exactly (same additions in the
        // same order, zeros skipped), with and without a reordering.
        // 42 unknowns: ten groups of four product rows and two rows left over.
        let n = 42;
        let k = scrambled_sparse_band(n, 0x9e37_79b9);
        let m = scrambled_sparse_band(n, 0x1234_5678);
        let c = scrambled_sparse_band(n, 0xdead_beef).map(|v| 0.1 * v);
        let t1: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let t2: Vec<f64> = (0..n).map(|i| (i as f64 * 0.91).cos()).collect();
        let load: Vec<f64> = (0..n).map(|i| if i % 4 == 0 { 1.5 } else { 0.0 }).collect();
        let stride: Vec<usize> = (0..n).map(|i| (i * 5) % n).collect();
        for perm in [None, Some(stride)] {
            let pm = |a: &DMatrix<f64>| match &perm {
                Some(p) => permuted(a, p),
                None => a.clone(),
            };
            let (kp, mp, cp) = (pm(&k), pm(&m), pm(&c));
            let (kl, ku) = bandwidth(&kp);
            let mut kb = Band::from_dense(&kp, kl, ku);
            assert!(kb.factor());
            let (ml, mu) = bandwidth(&mp);
            let (cl, cu) = bandwidth(&cp);
            let (mb, cb) = (Band::from_dense(&mp, ml, mu), Band::from_dense(&cp, cl, cu));
            // Reference: band kernels in the band order.
            let to_band = |v: &[f64]| -> Vec<f64> {
                (0..n)
                    .map(|k| v[perm.as_ref().map_or(k, |p| p[k])])
                    .collect()
            };
            let mut want = to_band(&load);
            mb.mul_add(&to_band(&t1), &mut want);
            cb.mul_add(&to_band(&t2), &mut want);
            kb.solve(&mut want);
            let rows = BandRows::new(&kb, &mb, &cb, perm.as_deref());
            let mut got = load.clone();
            let t12: Vec<f64> = t1.iter().chain(&t2).copied().collect();
            rows.solve_with(&t12, &mut got);
            for (kk, w) in want.iter().enumerate() {
                let i = perm.as_ref().map_or(kk, |p| p[kk]);
                assert_eq!(got[i].to_bits(), w.to_bits(), "unknown {i}");
            }
            // And it is the solution: K x = load + M t1 + C t2.
            let x = DVector::from_vec(got);
            let rhs = DVector::from_vec(load.clone())
                + &m * DVector::from_vec(t1.clone())
                + &c * DVector::from_vec(t2.clone());
            assert!((&k * x - rhs).amax() < 1e-12);
        }
    }

    #[test]
    fn small_lu_pivots() {
        let mut lu = SmallLu::new(3);
        lu.a.copy_from_slice(&[0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0]);
        assert!(lu.factor());
        // x = (1, 2, 3): b = (0*1 + 2*2 + 3, 1 + 2, 3 + 3) = (7, 3, 6)
        let mut b = [7.0, 3.0, 6.0];
        lu.solve(&mut b);
        for (x, e) in b.iter().zip([1.0, 2.0, 3.0]) {
            assert!((x - e).abs() < 1e-14);
        }
    }
}
