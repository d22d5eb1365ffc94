//! Adam (Kingma & Ba 2015, "Adam: a method for stochastic optimization", ICLR), with bias
//! correction, `beta1 = 0.9`, `beta2 = 0.999`, `eps = 1e-8`.

/// First moment decay.
pub(crate) const BETA1: f64 = 0.9;
/// Second moment decay.
pub(crate) const BETA2: f64 = 0.999;
/// Denominator guard.
pub(crate) const EPS: f64 = 1e-8;

/// The optimiser's state for one parameter vector.
#[derive(Debug, Clone)]
pub(crate) struct Adam {
    lr: f64,
    m: Vec<f64>,
    v: Vec<f64>,
    /// `BETA1^t`, `BETA2^t` after `t` steps.
    b1t: f64,
    b2t: f64,
}

impl Adam {
    /// Fresh state for `n` parameters, step size `lr`.
    pub(crate) fn new(n: usize, lr: f64) -> Adam {
        Adam {
            lr,
            m: vec![0.0; n],
            v: vec![0.0; n],
            b1t: 1.0,
            b2t: 1.0,
        }
    }

    /// One step: `m = b1 m + (1 - b1) g`, `v = b2 v + (1 - b2) g^2`,
    /// `p -= lr * (m / (1 - b1^t)) / (sqrt(v / (1 - b2^t)) + eps)`.
    pub(crate) fn step(&mut self, params: &mut [f64], grad: &[f64]) {
        self.b1t *= BETA1;
        self.b2t *= BETA2;
        let c1 = 1.0 / (1.0 - self.b1t);
        let c2 = 1.0 / (1.0 - self.b2t);
        for (((p, &g), m), v) in params
            .iter_mut()
            .zip(grad)
            .zip(self.m.iter_mut())
            .zip(self.v.iter_mut())
        {
            *m = BETA1 * *m + (1.0 - BETA1) * g;
            *v = BETA2 * *v + (1.0 - BETA2) * g * g;
            *p -= self.lr * (*m * c1) / ((*v * c2).sqrt() + EPS);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_step_moves_each_parameter_by_about_lr() {
        let mut a = Adam::new(3, 0.01);
        let mut p = vec![1.0, -2.0, 0.5];
        a.step(&mut p, &[3.0, -0.1, 0.0]);
        assert!((p[0] - 0.99).abs() < 1e-9);
        assert!((p[1] + 1.99).abs() < 1e-7);
        assert_eq!(p[2], 0.5);
    }

    #[test]
    fn minimises_a_quadratic() {
        let mut a = Adam::new(2, 0.05);
        let mut p = vec![3.0, -4.0];
        for _ in 0..2000 {
            let g = [2.0 * (p[0] - 1.0), 20.0 * (p[1] + 0.5)];
            a.step(&mut p, &g);
        }
        assert!(
            (p[0] - 1.0).abs() < 1e-3 && (p[1] + 0.5).abs() < 1e-3,
            "{p:?}"
        );
    }
}
