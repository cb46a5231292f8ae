//! What the web app asks of the page, through web-sys: its address, title and message
//! element, WebGPU's presence, downloads, the file picker, and the automation interface
//! (`window.bidirImage`, `window.bidirStats`).

use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;

/// The element of `web/index.html` that holds messages (loading, failures).
const MESSAGE_ID: &str = "bidir_message";

fn window() -> Result<web_sys::Window, String> {
    web_sys::window().ok_or_else(|| "no window".to_string())
}

pub fn document() -> Result<web_sys::Document, String> {
    window()?
        .document()
        .ok_or_else(|| "no document".to_string())
}

/// A JavaScript exception as text.
pub fn js_error(e: &JsValue) -> String {
    e.as_string()
        .or_else(|| {
            e.dyn_ref::<js_sys::Error>()
                .map(|e| String::from(e.message()))
        })
        .unwrap_or_else(|| format!("{e:?}"))
}

/// The page address's query string, with its `?`.
pub fn query() -> Result<String, String> {
    window()?.location().search().map_err(|e| js_error(&e))
}

pub fn has_webgpu() -> bool {
    window()
        .ok()
        .and_then(|w| js_sys::Reflect::get(&w.navigator(), &"gpu".into()).ok())
        .is_some_and(|gpu| !gpu.is_undefined() && !gpu.is_null())
}

pub fn set_title(title: &str) {
    if let Ok(d) = document() {
        d.set_title(title);
    }
}

/// Shows `text` in the page's message element, over the canvas (again, if the page had hidden
/// it), and says it in the title.
pub fn show_failure(text: &str) {
    set_title("bidir: failed");
    if let Ok(d) = document()
        && let Some(e) = d.get_element_by_id(MESSAGE_ID)
    {
        e.set_text_content(Some(text));
        e.set_class_name("failure");
        if let Some(e) = e.dyn_ref::<web_sys::HtmlElement>() {
            let _ = e.style().remove_property("display");
        }
    }
}

pub fn hide_message() {
    if let Ok(d) = document()
        && let Some(e) = d.get_element_by_id(MESSAGE_ID)
        && let Some(e) = e.dyn_ref::<web_sys::HtmlElement>()
    {
        let _ = e.style().set_property("display", "none");
    }
}

/// Publishes the finished image for automation: `window.bidirImage`, a Float32Array of
/// linear RGB, top row first, and `window.bidirStats`.
pub fn publish_image(rgb: &[f32], stats: &[(&str, JsValue)]) {
    let Ok(w) = window() else {
        return;
    };
    let image = js_sys::Float32Array::from(rgb);
    let _ = js_sys::Reflect::set(&w, &"bidirImage".into(), &image);
    let o = js_sys::Object::new();
    for (k, v) in stats {
        let _ = js_sys::Reflect::set(&o, &(*k).into(), v);
    }
    let _ = js_sys::Reflect::set(&w, &"bidirStats".into(), &o);
}

/// Offers `bytes` as a download named `name`.
pub fn download(name: &str, mime: &str, bytes: &[u8]) -> Result<(), String> {
    let array = js_sys::Uint8Array::from(bytes);
    let parts = js_sys::Array::of1(&array);
    let props = web_sys::BlobPropertyBag::new();
    props.set_type(mime);
    let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &props)
        .map_err(|e| js_error(&e))?;
    let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(|e| js_error(&e))?;
    let a = document()?
        .create_element("a")
        .map_err(|e| js_error(&e))?
        .dyn_into::<web_sys::HtmlAnchorElement>()
        .map_err(|_| "no anchor element".to_string())?;
    a.set_href(&url);
    a.set_download(name);
    a.click();
    web_sys::Url::revoke_object_url(&url).map_err(|e| js_error(&e))?;
    Ok(())
}

/// Files the user picked or dropped, read into memory, waiting for the next frame. A pick or
/// a drop arrives whole (a .gltf needs its .bin in the same batch): the readers push their
/// files together once all are read, never one by one between frames.
pub type Inbox = Rc<RefCell<Vec<Result<(String, Vec<u8>), String>>>>;

/// Opens the browser's file picker for scenes (a .glb, or a .gltf with its buffers and
/// images) and environment maps (.exr, .hdr); what is picked arrives in `inbox`, and `ctx`
/// repaints then.
pub fn pick_files(inbox: &Inbox, ctx: &egui::Context) -> Result<(), String> {
    let input = document()?
        .create_element("input")
        .map_err(|e| js_error(&e))?
        .dyn_into::<web_sys::HtmlInputElement>()
        .map_err(|_| "no input element".to_string())?;
    input.set_type("file");
    input.set_multiple(true);
    input.set_accept(".glb,.gltf,.bin,.png,.jpg,.jpeg,.exr,.hdr");
    let (inbox, ctx, picked) = (inbox.clone(), ctx.clone(), input.clone());
    let on_change = Closure::once(move || {
        let Some(files) = picked.files() else {
            return;
        };
        let files: Vec<web_sys::File> = (0..files.length()).filter_map(|i| files.get(i)).collect();
        wasm_bindgen_futures::spawn_local(async move {
            let mut batch = Vec::new();
            for file in files {
                let read = wasm_bindgen_futures::JsFuture::from(file.array_buffer())
                    .await
                    .map(|b| (file.name(), js_sys::Uint8Array::new(&b).to_vec()))
                    .map_err(|e| {
                        format!("{}: cannot read the file: {}", file.name(), js_error(&e))
                    });
                batch.push(read);
            }
            inbox.borrow_mut().extend(batch);
            ctx.request_repaint();
        });
    });
    input.set_onchange(Some(on_change.as_ref().unchecked_ref()));
    // The picker may be cancelled, and then the closure never runs: let it go with the page.
    on_change.forget();
    input.click();
    Ok(())
}

/// Reads files dropped on the page (egui hands them over as handles) into `inbox`.
pub fn read_dropped(files: Vec<egui::DroppedFileHandle>, inbox: &Inbox, ctx: &egui::Context) {
    let (inbox, ctx) = (inbox.clone(), ctx.clone());
    wasm_bindgen_futures::spawn_local(async move {
        let mut batch = Vec::new();
        for f in files {
            let name = f
                .path()
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
            let read = f
                .bytes_async()
                .await
                .map(|b| (name.clone(), b))
                .map_err(|e| format!("{name}: cannot read the file: {e}"));
            batch.push(read);
        }
        inbox.borrow_mut().extend(batch);
        ctx.request_repaint();
    });
}
