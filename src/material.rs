//! Substrate materials: Table 5 presets and the Table 6 rate dependence of Dragon Skin 20.

/// A Kao nonlinear elastic material (thesis section 2.3), in MPa and the thesis' units.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Preset name, or `custom`.
    pub name: String,
    /// Young's modulus E (MPa).
    pub e_mpa: f64,
    /// Kao material constant C_d of eq. 13 (N / mm^zeta, for the 25 mm wide sample).
    pub c_d: f64,
    /// Stress exponent n: eq. 14 allows 0 < n <= 1, a scene [`crate::model::MIN_N`] to 1.
    pub n: f64,
    /// zeta = (n + 1) / (2 n), eq. 12.
    pub zeta: f64,
    /// Physical test rate (mm/s) the properties belong to, where known.
    pub test_rate_mm_s: Option<f64>,
}

/// Table 5: (name, E MPa, C_d, n).
pub const PRESETS: [(&str, f64, f64, f64); 3] = [
    ("dragon_skin_10", 0.15, 2.58, 0.625),
    ("dragon_skin_20", 0.34, 5.813, 0.625),
    ("dragon_skin_30", 0.6, 10.33, 0.625),
];

/// Width h (mm) of the thesis' samples, to which Table 5's and Table 6's C_d belong: eq. 13 is
/// a fit of the force on the whole 25 mm width. A scene of another width keeps the material's
/// pressure law (the bed's K and m, per area) and scales the force with h (plane strain).
pub const SAMPLE_WIDTH_MM: f64 = 25.0;

/// E of Dragon Skin 20 (Table 5), the reference of the default mass scaling.
pub const DRAGON_SKIN_20_E_MPA: f64 = PRESETS[1].1;

/// Table 6: Dragon Skin 20, (rate mm/s, C_d, n).
pub const DS20_RATES: [(f64, f64, f64); 5] = [
    (0.1, 5.813, 0.625),
    (0.5, 6.104, 0.633),
    (2.0, 6.511, 0.649),
    (5.0, 6.918, 0.667),
    (10.0, 7.15, 0.676),
];

/// The rate at which Table 5 holds (the quasi-static tests).
pub const REFERENCE_RATE_MM_S: f64 = 0.1;

/// zeta = (n + 1) / (2 n), eq. 12.
pub fn zeta(n: f64) -> f64 {
    (n + 1.0) / (2.0 * n)
}

/// Names of the presets, for error messages.
pub fn preset_names() -> String {
    PRESETS.iter().map(|p| p.0).collect::<Vec<_>>().join(", ")
}

/// C_d and n of Dragon Skin 20 at a test rate, from Table 6.
///
/// Piecewise linear in log10(rate) between tabulated rates: the rates are spaced roughly
/// logarithmically and C_d rises about linearly in log(rate). Rates outside 0.1-10 mm/s are
/// refused rather than extrapolated. E is not in Table 6 and stays at its Table 5 value.
pub fn ds20_at_rate(rate: f64) -> Option<(f64, f64)> {
    let (lo, hi) = (DS20_RATES[0].0, DS20_RATES[DS20_RATES.len() - 1].0);
    if !(rate.is_finite() && rate >= lo && rate <= hi) {
        return None;
    }
    let x = rate.log10();
    for w in DS20_RATES.windows(2) {
        let (r0, c0, n0) = w[0];
        let (r1, c1, n1) = w[1];
        if rate <= r1 {
            let s = (x - r0.log10()) / (r1.log10() - r0.log10());
            return Some((c0 + s * (c1 - c0), n0 + s * (n1 - n0)));
        }
    }
    None
}

impl Material {
    /// A Table 5 preset at a physical test rate (Table 6 where the preset has a rate table).
    pub fn preset(name: &str, rate: f64) -> Result<Material, String> {
        let &(pname, e, c_d, n) = PRESETS
            .iter()
            .find(|p| p.0 == name)
            .ok_or_else(|| format!("unknown preset; valid presets: {}", preset_names()))?;
        let (c_d, n) = if pname == "dragon_skin_20" {
            ds20_at_rate(rate).ok_or_else(|| {
                format!(
                    "test rate outside Table 6 ({} to {} mm/s)",
                    DS20_RATES[0].0,
                    DS20_RATES[DS20_RATES.len() - 1].0
                )
            })?
        } else if rate == REFERENCE_RATE_MM_S {
            (c_d, n)
        } else {
            return Err(format!(
                "{pname} has no rate table: only its quasi-static properties at \
                 {REFERENCE_RATE_MM_S} mm/s are known (Table 5)"
            ));
        };
        Ok(Material {
            name: pname.to_string(),
            e_mpa: e,
            c_d,
            n,
            zeta: zeta(n),
            test_rate_mm_s: Some(rate),
        })
    }

    /// A material given by its three constants.
    pub fn custom(e_mpa: f64, c_d: f64, n: f64) -> Material {
        Material {
            name: "custom".to_string(),
            e_mpa,
            c_d,
            n,
            zeta: zeta(n),
            test_rate_mm_s: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_table_hits_its_rows_and_interpolates_in_log_rate() {
        for &(r, c, n) in &DS20_RATES {
            let (ci, ni) = ds20_at_rate(r).unwrap();
            assert!((ci - c).abs() < 1e-12 && (ni - n).abs() < 1e-12);
        }
        // sqrt(0.1 * 0.5) is halfway between the first two rows in log(rate).
        let (c, n) = ds20_at_rate((0.1f64 * 0.5).sqrt()).unwrap();
        assert!((c - (5.813 + 6.104) / 2.0).abs() < 1e-9);
        assert!((n - (0.625 + 0.633) / 2.0).abs() < 1e-9);
        assert!(ds20_at_rate(0.09).is_none());
        assert!(ds20_at_rate(10.5).is_none());
    }

    #[test]
    fn zeta_of_table5_exponent() {
        assert!((zeta(0.625) - 1.3).abs() < 1e-12);
        assert!((zeta(1.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn presets_without_rate_table_refuse_other_rates() {
        assert!(Material::preset("dragon_skin_30", 0.1).is_ok());
        assert!(Material::preset("dragon_skin_30", 2.0).is_err());
        let e = Material::preset("dragon_skin_40", 0.1).unwrap_err();
        assert!(e.contains("dragon_skin_10, dragon_skin_20, dragon_skin_30"));
    }
}
