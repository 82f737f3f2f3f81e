//! The HTML document of the report: text escaped, pictures embedded as base64 so that
//! the report is one self-contained file, tables, the style sheet and the script that
//! counts the decoded pictures.

use std::fmt::Write as _;

use anyhow::Result;
use rangefuse::render::{encode_png, Image};

/// Standard base64 (RFC 4648, with padding).
pub fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// `text` with `& < > " '` escaped for HTML.
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&#39;"),
            c => s.push(c),
        }
    }
    s
}

/// Collects the pictures and counts them.
pub(crate) struct Doc {
    /// The document so far.
    pub html: String,
    /// Pictures embedded so far.
    pub pictures: usize,
}

impl Doc {
    /// Embeds `img` as a PNG picture described by `alt`.
    pub fn png(&mut self, img: &Image, alt: &str) -> Result<()> {
        let bytes = encode_png(img)?;
        self.pictures += 1;
        write!(
            self.html,
            "<img src=\"data:image/png;base64,{}\" width=\"{}\" height=\"{}\" alt=\"{}\">",
            base64(&bytes),
            img.width,
            img.height,
            escape(alt)
        )?;
        Ok(())
    }

    /// Embeds `svg` (`width` by `height` pixels) described by `alt`.
    pub fn svg(&mut self, svg: &str, width: usize, height: usize, alt: &str) -> Result<()> {
        self.pictures += 1;
        write!(
            self.html,
            "<img src=\"data:image/svg+xml;base64,{}\" width=\"{width}\" height=\"{height}\" alt=\"{}\">",
            base64(svg.as_bytes()),
            escape(alt)
        )?;
        Ok(())
    }

    /// Appends a table of header `head` and `rows`.
    pub fn table(&mut self, head: &[&str], rows: &[Vec<String>]) -> Result<()> {
        self.html.push_str("<table><tr>");
        for h in head {
            write!(self.html, "<th>{}</th>", escape(h))?;
        }
        self.html.push_str("</tr>");
        for r in rows {
            self.html.push_str("<tr>");
            for c in r {
                write!(self.html, "<td>{}</td>", escape(c))?;
            }
            self.html.push_str("</tr>");
        }
        self.html.push_str("</table>\n");
        Ok(())
    }
}

/// The report's style sheet.
pub(crate) const STYLE: &str =
    "body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1100px;color:#222}\
h1{font-size:1.6em}h2{font-size:1.25em;margin-top:1.8em;border-bottom:1px solid #ddd}\
table{border-collapse:collapse;margin:.6em 0;font-size:.92em}\
td,th{border:1px solid #ccc;padding:.2em .6em;text-align:right}th{background:#f3f3f3}\
td:first-child,th:first-child{text-align:left}\
.maps{display:grid;grid-template-columns:repeat(3,auto);gap:6px;justify-content:start}\
.maps figure{margin:0}.maps figcaption{font-size:.85em;color:#555}\
img{border:1px solid #eee}pre{background:#f7f7f7;padding:.6em;overflow:auto;font-size:.8em}";

/// A small script that records, once the page has loaded, how many pictures decoded
/// (on the root element's `data-images-decoded` / `data-images-total`, and in the
/// footer), so that a browser test, or a reader, sees at once whether every picture
/// is there.
pub(crate) const CHECK: &str = "<script>window.addEventListener('load',function(){\
var im=document.images,ok=0;for(var i=0;i<im.length;i++){if(im[i].complete&&im[i].naturalWidth>0){ok++;}}\
document.documentElement.setAttribute('data-images-total',im.length);\
document.documentElement.setAttribute('data-images-decoded',ok);\
var f=document.getElementById('image-check');if(f){f.textContent=ok+' of '+im.length+' pictures decoded';}});</script>";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        let cases = [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ];
        for (i, o) in cases {
            assert_eq!(base64(i.as_bytes()), o);
        }
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}

/// A length in world units as the report prints it.
pub(crate) fn fmt_len(v: f64) -> String {
    format!("{v:.6}")
}
