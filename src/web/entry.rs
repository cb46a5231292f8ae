//! The page's start: checks for WebGPU, opens eframe on the canvas with a device that has the
//! adapter's own limits (the passes need up to 10 storage buffers per stage, two more than the
//! default 8 a page gets unless it asks), and shows what went wrong in the page when
//! anything does.

use super::app::WebApp;
use super::browser;
use std::sync::Arc;
use wasm_bindgen::JsCast;

/// The canvas and the message element of `web/index.html`.
const CANVAS_ID: &str = "bidir_canvas";

pub fn start() {
    eframe::WebLogger::init(log::LevelFilter::Info).ok();
    // A panic stops the page (wasm32 aborts): say so in it rather than freeze. eframe's
    // runner installs its own hook later (it logs the panic to the console) and calls this one.
    std::panic::set_hook(Box::new(|info| {
        browser::show_failure(&format!(
            "bidir stopped on an internal error: {info}. The browser's console has the details."
        ));
    }));
    wasm_bindgen_futures::spawn_local(async {
        if let Err(e) = run().await {
            log::error!("{e}");
            browser::show_failure(&e);
        }
    });
}

async fn run() -> Result<(), String> {
    if !browser::has_webgpu() {
        return Err(
            "This browser has no WebGPU, which bidir needs: use a recent Chrome, Edge \
                    or Firefox (in Chromium on Linux, start it with --enable-unsafe-webgpu)."
                .into(),
        );
    }
    let canvas = browser::document()?
        .get_element_by_id(CANVAS_ID)
        .ok_or_else(|| format!("the page has no element #{CANVAS_ID}"))?
        .dyn_into::<web_sys::HtmlCanvasElement>()
        .map_err(|_| format!("#{CANVAS_ID} is not a canvas"))?;
    let options = super::page_options::PageOptions::parse(&browser::query()?)?;
    let mut setup = egui_wgpu::WgpuSetupCreateNew::without_display_handle();
    setup.instance_descriptor.backends = wgpu::Backends::BROWSER_WEBGPU;
    setup.device_descriptor = Arc::new(|adapter: &wgpu::Adapter| wgpu::DeviceDescriptor {
        label: Some("bidir"),
        required_features: wgpu::Features::empty(),
        required_limits: adapter.limits(),
        ..Default::default()
    });
    let web_options = eframe::WebOptions {
        wgpu_options: egui_wgpu::WgpuConfiguration {
            wgpu_setup: egui_wgpu::WgpuSetup::CreateNew(setup),
            ..Default::default()
        },
        ..Default::default()
    };
    eframe::WebRunner::new()
        .start(
            canvas,
            web_options,
            Box::new(move |cc| Ok(Box::new(WebApp::new(cc, options)?))),
        )
        .await
        .map_err(|e| format!("the page could not start: {}", browser::js_error(&e)))?;
    browser::hide_message();
    Ok(())
}
