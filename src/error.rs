//! Errors a scene file can raise: each names the file, the field, the value and the reason.

use std::fmt;
use std::path::PathBuf;

/// One invalid value in a parsed scene.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// Dotted key path, e.g. `scales.angle_deg`.
    pub field: String,
    /// The offending value as written (or derived, e.g. a gap).
    pub value: String,
    pub reason: String,
}

impl FieldError {
    pub fn new(field: &str, value: impl fmt::Display, reason: impl Into<String>) -> Self {
        let mut value = value.to_string();
        // 1e-30 as written, not 0.000000000000000000000000000001 (a float's Display).
        if let Some(v) = value.parse::<f64>().ok().filter(|v| v.is_finite()) {
            let exp = format!("{v:e}");
            if value.len() > 10 && exp.len() + 3 < value.len() {
                value = exp;
            }
        }
        FieldError {
            field: field.to_string(),
            value,
            reason: reason.into(),
        }
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "field `{}` = {}: {}",
            self.field, self.value, self.reason
        )
    }
}

/// Why a scene file could not become a model.
#[derive(Debug)]
pub enum SceneError {
    /// The file could not be read.
    Io {
        file: PathBuf,
        source: std::io::Error,
    },
    /// TOML syntax, unknown or missing key, or a value of the wrong type.
    Parse {
        file: PathBuf,
        /// 1-based line and column, where the parser knows them.
        position: Option<(usize, usize)>,
        /// Dotted key path; empty for a syntax error outside any key.
        field: String,
        message: String,
    },
    /// Well-formed TOML whose values do not describe a physical scene.
    Invalid {
        file: PathBuf,
        errors: Vec<FieldError>,
    },
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneError::Io { file, source } => {
                write!(f, "{}: cannot read scene: {}", file.display(), source)
            }
            SceneError::Parse {
                file,
                position,
                field,
                message,
            } => {
                write!(f, "{}", file.display())?;
                if let Some((line, col)) = position {
                    write!(f, ":{line}:{col}")?;
                }
                if field.is_empty() {
                    write!(f, ": TOML error: {message}")
                } else {
                    write!(f, ": field `{field}`: {message}")
                }
            }
            SceneError::Invalid { file, errors } => {
                for (i, e) in errors.iter().enumerate() {
                    if i > 0 {
                        writeln!(f)?;
                    }
                    write!(f, "{}: {}", file.display(), e)?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for SceneError {}

#[cfg(test)]
mod tests {
    use super::FieldError;

    #[test]
    fn long_numbers_are_shown_in_exponent_form() {
        assert_eq!(FieldError::new("a", 1e-30, "r").value, "1e-30");
        assert_eq!(FieldError::new("a", 1e18 as u64, "r").value, "1e18");
        assert_eq!(FieldError::new("a", 0.2, "r").value, "0.2");
        assert_eq!(FieldError::new("a", 100000, "r").value, "100000");
        assert_eq!(FieldError::new("a", 10.0000001, "r").value, "10.0000001");
        assert_eq!(
            FieldError::new("a", "\"x000000\"", "r").value,
            "\"x000000\""
        );
    }
}
