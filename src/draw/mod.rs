//! Drawings in plain SVG, apart from the JSON report: charts of the benchmarks and the
//! reproduction ([`chart`]), the packing with its loops ([`packing`]) and its rigid clusters ([`rigidity`]). No dependency: text is
//! `<text>` elements, so no font library is needed.

pub mod chart;
pub mod packing;
pub mod rigidity;
pub mod ring;

/// Escape text for XML.
pub fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
