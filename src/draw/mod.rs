//! Drawings in plain SVG, apart from the JSON report: charts of the benchmarks and the
//! reproduction ([`chart`]), and the packing with its loops ([`packing`]). No dependency: text is
//! `<text>` elements, so no font library is needed.

pub mod chart;
pub mod packing;

/// Escape text for XML.
pub fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
