//! placeholder
use super::NavDecodeSummary;
use serde_json::Value;
pub(super) fn decode(
    _input: &[u8],
    _summary: &mut NavDecodeSummary,
    _emit: &mut impl FnMut(Value) -> std::io::Result<()>,
) -> std::io::Result<()> {
    Ok(())
}
