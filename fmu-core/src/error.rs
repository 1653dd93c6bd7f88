//! The error a model reports, apart from the model trait so that the state records
//! (`record`) can report in it too.

/// A failure a model reports (an invalid parameter, a step it cannot take). The message should
/// name the variable concerned; it reaches the importer's logger.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelError(pub String);

impl ModelError {
    pub fn new(msg: impl std::fmt::Display) -> Self {
        Self(msg.to_string())
    }
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
