//! The resolved case written back as TOML: every default filled in, numbers in SI.

use super::case::Case;
use crate::runner::VERSION;

/// The resolved case as TOML, with a header comment.
pub fn resolved_text(case: &Case, source: &str) -> String {
    let body = toml::to_string(case)
        .unwrap_or_else(|e| format!("# the resolved case could not be written: {e}\n"));
    format!(
        "{} {VERSION} from {source}: every default filled in, numbers in SI.\n\
         # Running this file again gives the same results.\n\n{body}",
        crate::output::CASE_HEADER
    )
}
