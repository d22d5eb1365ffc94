//! The input marginals of SMR from a Table 4.3-shaped statistics table: one slope ID and one
//! soil ID give the seven independent normals of the speed model's inputs.

use surrogate_gp::Marginal;
use terrain_field::tables::StatsTable;

use super::model::SPEED_INPUTS;
use crate::error::{ReliabilityError, Result};

/// The mean of a marginal (the "mean values" input of [`super::SmrCell::speed_at_mean`]).
pub(crate) fn marginal_mean(m: &Marginal) -> f64 {
    match *m {
        Marginal::Normal { mean, .. } => mean,
        Marginal::Uniform { lower, upper } => 0.5 * (lower + upper),
        Marginal::LogUniform { lower, upper } => (upper - lower) / (upper / lower).ln(),
    }
}

/// The seven input marginals of a cell with slope ID `slope_id` and soil ID `soil_id` in a
/// Table 4.3-shaped statistics table (normals; model input order). The slope marginal is in
/// the table's slope unit ([`StatsTable::slope_unit`]); the estimators turn each slope
/// sample into degrees. Error naming the ID or parameter that is missing.
pub fn id_marginals(table: &StatsTable, slope_id: i32, soil_id: i32) -> Result<Vec<Marginal>> {
    let slope = table.slope.as_ref().ok_or(ReliabilityError::invalid(
        "table",
        &table.table,
        "has no slope statistics (use a continuous slope map instead)",
    ))?;
    let s = slope
        .stat(slope_id, "slope")
        .ok_or(ReliabilityError::InvalidParameter {
            name: "slope_id",
            value: slope_id.to_string(),
            reason: "not in the table's slope IDs",
        })?;
    let mut m = vec![Marginal::Normal {
        mean: s.mean,
        std: s.std,
    }];
    m.extend(soil_marginals(table, soil_id)?);
    Ok(m)
}

/// The six soil marginals `[k_phi, k_c, n, c, phi, K]` of soil ID `soil_id`.
pub fn soil_marginals(table: &StatsTable, soil_id: i32) -> Result<Vec<Marginal>> {
    if table.soil.id(soil_id).is_none() {
        return Err(ReliabilityError::InvalidParameter {
            name: "soil_id",
            value: soil_id.to_string(),
            reason: "not in the table's soil IDs",
        });
    }
    SPEED_INPUTS[1..]
        .iter()
        .map(|name| {
            let st = table
                .soil
                .stat(soil_id, name)
                .ok_or(ReliabilityError::InvalidParameter {
                    name: "soil parameter",
                    value: (*name).to_string(),
                    reason: "missing from the table's soil statistics",
                })?;
            let m = normal_or_fixed(st.mean, st.std);
            m.check()?;
            Ok(m)
        })
        .collect()
}

/// A normal marginal; a zero standard deviation (a known value) becomes a vanishingly
/// narrow normal so that the marginal stays valid.
fn normal_or_fixed(mean: f64, std: f64) -> Marginal {
    let std = if std == 0.0 {
        mean.abs().max(1.0) * 1e-300
    } else {
        std
    };
    Marginal::Normal { mean, std }
}
