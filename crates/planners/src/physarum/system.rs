//! The linear system of one Physarum iteration: Kirchhoff's law (Eq. 4.20) as the grounded
//! weighted Laplacian `sum_i w_ij (p_j - p_i) = b_j`, `w = D / L`, over the live edges of the
//! components that hold a source, one node of each (a sink) held at pressure 0.
//!
//! The sparsity pattern and its symbolic Cholesky factorisation (AMD ordering) are kept
//! across iterations: an edge that dies becomes a structural zero, and a node cut off from
//! every source is decoupled (diagonal 1, right-hand side 0, so its pressure is 0 and its
//! edges carry no flux). The pattern is rebuilt when a component loses its grounded node or
//! when fewer than half of the pattern's edges are alive (so the factorisation shrinks with
//! the network).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

use crate::error::{PlanError, Result};
use crate::graph::Graph;

const NONE: u32 = u32::MAX;

/// The pattern, its factorisation and the scratch of the per-iteration reachability.
pub(super) struct System {
    /// Grounded nodes (one sink per component at build time).
    ground: Vec<bool>,
    /// Per pattern edge: `(edge, off-diagonal slot or NONE, diag slot of a, diag slot of b)`.
    edge_slots: Vec<(u32, u32, u32, u32)>,
    /// Diagonal slot of each unknown.
    diag_slot: Vec<u32>,
    /// Node of each unknown.
    node_of: Vec<u32>,
    pattern: SymbolicSparseColMat<u32>,
    values: Vec<f64>,
    x: Vec<f64>,
    symbolic: SymbolicCholesky<u32>,
    l_values: Vec<f64>,
    buf: MemBuffer,
    /// Whether each node is reached from a source over live edges (its pressure solved).
    pub solved: Vec<bool>,
    queue: Vec<u32>,
}

/// Marks the nodes reached from `sources` over live edges, one component at a time, and
/// calls `per_component(members)` for each; stops at its first error.
fn components(
    g: &Graph,
    alive: &[bool],
    sources: &[usize],
    seen: &mut [bool],
    queue: &mut Vec<u32>,
    mut per_component: impl FnMut(&[u32]) -> Result<()>,
) -> Result<()> {
    seen.iter_mut().for_each(|s| *s = false);
    queue.clear();
    for &s in sources {
        if seen[s] {
            continue;
        }
        let start = queue.len();
        seen[s] = true;
        queue.push(s as u32);
        let mut head = start;
        while head < queue.len() {
            let u = queue[head] as usize;
            head += 1;
            for &(v, k) in g.neighbours(u) {
                if alive[k as usize] && !seen[v as usize] {
                    seen[v as usize] = true;
                    queue.push(v);
                }
            }
        }
        per_component(&queue[start..])?;
    }
    Ok(())
}

fn balance_error(members: &[u32], rhs_of: &[f64]) -> Option<PlanError> {
    let balance: f64 = members.iter().map(|&v| rhs_of[v as usize]).sum();
    (balance.abs() >= 0.5).then(|| PlanError::NoPath {
        from: "a start".into(),
        to: "the goals".into(),
        detail: format!(
            "its connected part of the network holds {} more starts than goals",
            balance.round()
        ),
    })
}

fn symbolic_error(e: faer::sparse::FaerError) -> PlanError {
    PlanError::Solve {
        iteration: 0,
        detail: format!("symbolic factorisation: {e:?}"),
    }
}

/// The upper triangle of the pattern over the unknowns: per column `j` the rows `i < j` of
/// its live edges, ascending, then the diagonal.
fn upper_pattern(
    g: &Graph,
    alive: &[bool],
    unknown: &[u32],
    node_of: &[u32],
) -> (Vec<u32>, Vec<u32>) {
    let mut col_ptr = Vec::with_capacity(node_of.len() + 1);
    let mut row_idx = Vec::new();
    col_ptr.push(0u32);
    for (j, &v) in node_of.iter().enumerate() {
        let start = row_idx.len();
        for &(w, k) in g.neighbours(v as usize) {
            let i = unknown[w as usize];
            if alive[k as usize] && i != NONE && (i as usize) < j {
                row_idx.push(i);
            }
        }
        row_idx[start..].sort_unstable();
        row_idx.push(j as u32);
        col_ptr.push(row_idx.len() as u32);
    }
    (col_ptr, row_idx)
}

impl System {
    /// A new pattern over the live edges of the sources' components.
    pub fn build(g: &Graph, alive: &[bool], sources: &[usize], rhs_of: &[f64]) -> Result<System> {
        let n = g.node_count();
        let mut solved = vec![false; n];
        let mut queue = Vec::new();
        let mut ground = vec![false; n];
        components(g, alive, sources, &mut solved, &mut queue, |members| {
            if let Some(e) = balance_error(members, rhs_of) {
                return Err(e);
            }
            let sink = members.iter().find(|&&v| rhs_of[v as usize] < 0.0);
            match sink {
                Some(&t) => {
                    ground[t as usize] = true;
                    Ok(())
                }
                None => Err(balance_error(&[], rhs_of).unwrap_or(PlanError::NoPath {
                    from: "a start".into(),
                    to: "any goal".into(),
                    detail: "no goal in its connected part of the network".into(),
                })),
            }
        })?;
        let mut unknown = vec![NONE; n];
        let mut node_of: Vec<u32> = Vec::new();
        for v in 0..n {
            if solved[v] && !ground[v] {
                unknown[v] = node_of.len() as u32;
                node_of.push(v as u32);
            }
        }
        let nu = node_of.len();
        // A fill-reducing order (AMD) first; the pattern is then built in that order, so
        // the numeric factorisation of every iteration needs no permutation.
        let (col_ptr, row_idx) = upper_pattern(g, alive, &unknown, &node_of);
        let probe = SymbolicSparseColMatRef::new_checked(nu, nu, &col_ptr, None, &row_idx);
        let amd = factorize_symbolic_cholesky(
            probe,
            Side::Upper,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(symbolic_error)?;
        if let Some(perm) = amd.perm() {
            let (fwd, inv) = perm.arrays();
            node_of = fwd.iter().map(|&i| node_of[i as usize]).collect();
            for u in unknown.iter_mut().filter(|u| **u != NONE) {
                *u = inv[*u as usize];
            }
        }
        let (col_ptr, row_idx) = upper_pattern(g, alive, &unknown, &node_of);
        // Slots: the diagonal is the last entry of its column (rows ascending, i <= j).
        let diag_slot: Vec<u32> = col_ptr[1..].iter().map(|&e| e - 1).collect();
        let mut off_slot = vec![NONE; g.edge_count()];
        for (j, &v) in node_of.iter().enumerate() {
            let rows = &row_idx[col_ptr[j] as usize..col_ptr[j + 1] as usize];
            for &(w, k) in g.neighbours(v as usize) {
                let i = unknown[w as usize];
                if alive[k as usize] && i != NONE && (i as usize) < j {
                    let at = rows.binary_search(&i).expect("pattern holds the edge");
                    off_slot[k as usize] = col_ptr[j] + at as u32;
                }
            }
        }
        let ds = |v: usize| match unknown[v] {
            NONE => NONE,
            j => diag_slot[j as usize],
        };
        let edge_slots = g
            .edges()
            .iter()
            .enumerate()
            .filter(|&(k, e)| alive[k] && solved[e.a as usize] && solved[e.b as usize])
            .map(|(k, e)| (k as u32, off_slot[k], ds(e.a as usize), ds(e.b as usize)))
            .collect();
        let nnz = row_idx.len();
        let pattern = SymbolicSparseColMat::new_checked(nu, nu, col_ptr, None, row_idx);
        let symbolic = factorize_symbolic_cholesky(
            pattern.as_ref(),
            Side::Upper,
            SymmetricOrdering::Identity,
            CholeskySymbolicParams::default(),
        )
        .map_err(symbolic_error)?;
        let req = symbolic
            .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        Ok(System {
            ground,
            edge_slots,
            diag_slot,
            node_of,
            values: vec![0.0; nnz],
            pattern,
            x: vec![0.0; nu],
            l_values: vec![0.0; symbolic.len_val()],
            symbolic,
            buf: MemBuffer::new(req),
            solved,
            queue,
        })
    }

    /// Edges in the pattern.
    pub fn pattern_edges(&self) -> usize {
        self.edge_slots.len()
    }

    /// After edges died: marks the nodes still reached from a source. `Ok(false)` when the
    /// pattern no longer fits (a component without its grounded node).
    pub fn refresh(
        &mut self,
        g: &Graph,
        alive: &[bool],
        sources: &[usize],
        rhs_of: &[f64],
    ) -> Result<bool> {
        let mut fits = true;
        let ground = &self.ground;
        components(
            g,
            alive,
            sources,
            &mut self.solved,
            &mut self.queue,
            |members| {
                if let Some(e) = balance_error(members, rhs_of) {
                    return Err(e);
                }
                if members.iter().filter(|&&v| ground[v as usize]).count() != 1 {
                    fits = false;
                }
                Ok(())
            },
        )?;
        Ok(fits)
    }

    /// Pressures into `p` (0 at grounded and unreached nodes).
    pub fn pressures(
        &mut self,
        g: &Graph,
        d: &[f64],
        alive: &[bool],
        rhs_of: &[f64],
        p: &mut [f64],
    ) -> std::result::Result<(), String> {
        self.values.iter_mut().for_each(|v| *v = 0.0);
        let edges = g.edges();
        for &(k, off, da, db) in &self.edge_slots {
            let e = edges[k as usize];
            if !alive[k as usize] || !self.solved[e.a as usize] || !self.solved[e.b as usize] {
                continue;
            }
            let w = d[k as usize] / e.len;
            if off != NONE {
                self.values[off as usize] = -w;
            }
            if da != NONE {
                self.values[da as usize] += w;
            }
            if db != NONE {
                self.values[db as usize] += w;
            }
        }
        for (j, &v) in self.node_of.iter().enumerate() {
            if self.solved[v as usize] {
                self.x[j] = rhs_of[v as usize];
            } else {
                self.values[self.diag_slot[j] as usize] = 1.0;
                self.x[j] = 0.0;
            }
        }
        p.iter_mut().for_each(|x| *x = 0.0);
        let nu = self.x.len();
        if nu == 0 {
            return Ok(());
        }
        let a = SparseColMatRef::new(self.pattern.as_ref(), &self.values);
        let llt = self
            .symbolic
            .factorize_numeric_llt::<f64>(
                &mut self.l_values,
                a,
                Side::Upper,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut self.buf),
                Default::default(),
            )
            .map_err(|e| format!("numeric Cholesky: {e:?}"))?;
        llt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut self.x, nu, 1),
            Par::Seq,
            MemStack::new(&mut self.buf),
        );
        for (j, &v) in self.node_of.iter().enumerate() {
            p[v as usize] = self.x[j];
        }
        Ok(())
    }
}
