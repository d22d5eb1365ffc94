//! A limit state in an input schema's coordinates: AK-MCS fits its GP on population rows,
//! so when the GP should see `log10` of the sinkage moduli the population is drawn in those
//! coordinates, and [`CoordLimitState`] maps each row back to values (`10^z` for a `Log10`
//! input) before the model sees it.

use ormp_core::schema::InputSchema;

use crate::error::{ReliabilityError, Result};
use crate::limit_state::LimitState;

/// `g(values(z))` for a limit state `g` of raw values.
pub struct CoordLimitState<'a, L: LimitState + ?Sized> {
    inner: &'a L,
    schema: InputSchema,
}

impl<'a, L: LimitState + ?Sized> CoordLimitState<'a, L> {
    /// `inner` seen in `schema`'s coordinates; the dimensions must agree.
    pub fn new(inner: &'a L, schema: InputSchema) -> Result<Self> {
        if schema.dim() != inner.dim() {
            return Err(ReliabilityError::DimensionMismatch {
                what: "schema inputs vs limit-state inputs",
                expected: inner.dim(),
                got: schema.dim(),
            });
        }
        Ok(CoordLimitState { inner, schema })
    }

    /// The schema.
    pub fn schema(&self) -> &InputSchema {
        &self.schema
    }
}

impl<L: LimitState + ?Sized> LimitState for CoordLimitState<'_, L> {
    fn dim(&self) -> usize {
        self.schema.dim()
    }

    fn name(&self) -> String {
        let logs: Vec<String> = self
            .schema
            .inputs
            .iter()
            .filter(|i| i.scale == ormp_core::schema::Scale::Log10)
            .map(|i| i.name.clone())
            .collect();
        format!("{} (log10 of {})", self.inner.name(), logs.join(", "))
    }

    fn eval(&self, z: &[f64]) -> Result<f64> {
        self.inner.eval(&self.schema.to_values(z))
    }

    fn eval_batch(&self, z: &[f64]) -> Result<Vec<f64>> {
        self.inner.eval_batch(&self.schema.to_values(z))
    }
}
