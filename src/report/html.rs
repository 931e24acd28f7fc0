//! REPORT.md as one self-contained HTML page: the Markdown rendered by pulldown-cmark, every
//! image inlined as a data URI, so that a browser opens the file from disk with nothing beside it.

use crate::error::{BimixError, Result};
use base64::Engine as _;
use pulldown_cmark::{html, CowStr, Event, Options, Parser, Tag};
use std::path::Path;

/// Marks the body, once the page has loaded, with how many of its images decoded (`3/3`): a
/// headless browser's DOM dump then shows whether every inlined image is readable.
const PROBE: &str = "<script>window.addEventListener('load',function(){var im=Array.prototype.slice.call(document.images);\
document.body.setAttribute('data-images-loaded',im.filter(function(i){return i.complete&&i.naturalWidth>0}).length+'/'+im.length)})</script>";

const STYLE: &str = "body{font-family:sans-serif;max-width:1000px;margin:2em auto;padding:0 1em;color:#222}\
table{border-collapse:collapse;margin:1em 0;font-size:14px}th,td{border:1px solid #bbb;padding:3px 8px;text-align:left}\
th{background:#eee}img{max-width:100%;border:1px solid #ddd;margin:0.5em 0}code{background:#f4f4f4}";

/// Render `md` (whose image paths are relative to `base`) as a page titled `title`. A missing
/// image is an error naming it, not a broken page.
pub fn to_html(md: &str, base: &Path, title: &str) -> Result<String> {
    let mut missing = None;
    let events = Parser::new_ext(md, Options::ENABLE_TABLES).map(|ev| match ev {
        Event::Start(Tag::Image { link_type, dest_url, title, id }) => {
            let path = base.join(dest_url.as_ref());
            let url = match std::fs::read(&path) {
                Ok(bytes) => CowStr::from(format!("data:image/png;base64,{}", base64::engine::general_purpose::STANDARD.encode(bytes))),
                Err(_) => {
                    missing.get_or_insert(path.display().to_string());
                    dest_url
                }
            };
            Event::Start(Tag::Image { link_type, dest_url: url, title, id })
        }
        e => e,
    });
    let mut body = String::new();
    html::push_html(&mut body, events);
    if let Some(m) = missing {
        return Err(BimixError::Input { what: "report.html".into(), detail: format!("the image {m} is missing") });
    }
    Ok(format!("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{title}</title><style>{STYLE}</style>{PROBE}</head>\n<body>\n{body}</body></html>\n"))
}
