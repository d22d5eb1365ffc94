//! Batches of design points per AK-MCS iteration, for limit states whose evaluations can
//! run in parallel (`options.batch = K > 1`): the *kriging believer* of Ginsbourger, Le
//! Riche and Carraro (2010, "Kriging is well-suited to parallelize optimization", Sec.
//! 3.2), applied to the learning functions of AK-MCS.
//!
//! *The rule.* The first point is the one a single-point iteration takes (`argmin U`,
//! Echard et al. 2011, Eqs. 12-13; `argmax EFF`; `argmax sigma`). It is then added to a copy
//! of the model (the *believer*) with its predicted mean as a pseudo-observation, the
//! candidates are re-scored with the believer, the best is taken and added the same way, and
//! so on until `K` points are chosen. The `K` true values are then computed as one call of
//! [`LimitState::eval_batch`](crate::LimitState::eval_batch) (one JSON-lines batch for an external simulator) and added to
//! the true model; the calls count `K` per iteration.
//!
//! *Why the points spread.* A pseudo-observation equal to the predicted mean has zero
//! innovation, so in the Kriging update (see [`screen`](super::screen)) `mu'(x) = mu(x) +
//! c(x, x*) e* / s*^2 = mu(x)` everywhere, while `sigma'^2(x) = sigma^2(x) - c(x, x*)^2 /
//! s*^2` collapses near `x*` (and the re-profiled process variance shrinks by `n / (n + 1)`,
//! since the generalised residual gains nothing). Points near a chosen one therefore lose
//! their claim (their `U` grows), and the next pick lands elsewhere on the limit state.
//!
//! *Lazy re-scoring.* With the means fixed and every standard deviation non-increasing,
//! each score (`U = |mu| / sigma`, `-sigma`, and `-EFF`, since `EFF(mu, sigma) = sigma
//! h(mu / sigma)` with `h` decreasing in `|mu / sigma|`, Bichon et al. 2008, Eq. 9) can only
//! grow under the believer. The candidates are sorted by their current score and re-scored
//! in that order, in chunks, until the next current score is no better than the best
//! re-scored one: no candidate after it can win, so the pick is that of re-scoring all of
//! them (to rounding), at the cost of the few near the top.

use surrogate_gp::Gp;

use super::{State, ValidAkMcsOptions};
use crate::error::Result;
use crate::population::Population;

/// Candidates re-scored at once by the believer (one batched prediction).
const RESCORE_CHUNK: usize = 64;

impl ValidAkMcsOptions {
    /// The `k` rows of one batch, `first` (the single-point pick) first, chosen by the
    /// kriging believer (see the module docs) among the candidates [`candidates`](ValidAkMcsOptions::candidates)
    /// gives; fewer when the candidates run out.
    pub(super) fn select_batch(
        &self,
        model: &Gp,
        pop: &Population,
        st: &State,
        first: usize,
        k: usize,
    ) -> Result<Vec<usize>> {
        let mut chosen = vec![first];
        if k <= 1 {
            return Ok(chosen);
        }
        let mut order: Vec<(f64, usize)> = self
            .candidates(st)
            .iter()
            .filter(|&&i| i != first)
            .map(|&i| (self.score(st.mean[i], st.sd[i]), i))
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut taken = vec![false; order.len()];
        let mut believer = model.clone();
        believer.add_point(pop.row(first), st.mean[first])?;
        let d = pop.dim();
        let mut xa = Vec::with_capacity(RESCORE_CHUNK * d);
        let (mut m, mut v) = (vec![0.0; RESCORE_CHUNK], vec![0.0; RESCORE_CHUNK]);
        while chosen.len() < k {
            // Best re-scored candidate: (score, position in `order`, believer's mean).
            let mut best: Option<(f64, usize, f64)> = None;
            let mut start = 0;
            'scan: while start < order.len() {
                let pos: Vec<usize> = (start..order.len())
                    .filter(|&p| !taken[p])
                    .take(RESCORE_CHUNK)
                    .collect();
                let Some(&last) = pos.last() else { break };
                start = last + 1;
                xa.clear();
                for &p in &pos {
                    xa.extend_from_slice(pop.row(order[p].1));
                }
                let n = pos.len();
                believer.predict_into(&xa, &mut m[..n], &mut v[..n])?;
                for (j, &p) in pos.iter().enumerate() {
                    if best.is_some_and(|(b, _, _)| order[p].0 >= b) {
                        break 'scan;
                    }
                    let s = self.score(m[j], v[j].max(0.0).sqrt());
                    if best.is_none_or(|(b, _, _)| s < b) {
                        best = Some((s, p, m[j]));
                    }
                }
            }
            let Some((_, p, mean)) = best else { break };
            taken[p] = true;
            let i = order[p].1;
            chosen.push(i);
            if chosen.len() < k {
                believer.add_point(pop.row(i), mean)?;
            }
        }
        Ok(chosen)
    }
}
