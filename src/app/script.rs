//! Scripted runs for the demo tests: window changes, key presses and overlay clicks at
//! given frames.

use super::State;
use anyhow::{bail, Context as _, Result};
use std::time::Instant;
use winit::dpi::PhysicalSize;
use winit::keyboard::KeyCode;

/// Parses `--click-script`: `LABEL@FRAME` items separated by commas.
pub fn parse_click_script(text: &str) -> Result<Vec<(String, u64)>> {
    text.split(',')
        .filter(|t| !t.trim().is_empty())
        .map(|t| {
            let (label, frame) = t.rsplit_once('@').with_context(|| format!("click {t:?}: use LABEL@FRAME"))?;
            Ok((label.trim().to_string(), frame.trim().parse().with_context(|| format!("click {t:?}: frame"))?))
        })
        .collect()
}

/// Scripted window changes for the demo test: small, tiny, back, minimize, restore.
pub(super) fn script_step(s: &mut State) {
    let sizes = [(6, (320, 200)), (12, (64, 48)), (18, (1, 1)), (24, (640, 400))];
    for (at, (w, h)) in sizes {
        if s.frame == at {
            let _ = s.window.request_inner_size(PhysicalSize::new(w, h));
        }
    }
    if s.frame == 30 && s.minimized_at.is_none() {
        s.window.set_minimized(true);
        s.minimized_at = Some(Instant::now());
    }
}

/// A scripted click on the overlay widget `label` at frame `at`: the pointer moves there
/// and presses, the next frame it releases; egui reads these as it reads winit's events.
pub(super) fn script_click(s: &mut State, label: &str, at: u64) -> Result<()> {
    let Some(o) = s.overlay.as_mut() else { bail!("--click-script needs the overlay") };
    if s.frame != at && s.frame != at + 1 {
        return Ok(());
    }
    let pressed = s.frame == at;
    let pos = match o.pressed_at.take() {
        Some(pos) if !pressed => pos,
        _ => {
            let Some(rect) = o.widgets.iter().find(|(l, _)| l == label).map(|(_, r)| *r) else {
                bail!("no overlay widget {label:?} (have: {:?})", o.widgets.iter().map(|(l, _)| l).collect::<Vec<_>>())
            };
            rect.left_center() + egui::vec2(8.0, 0.0)
        }
    };
    if pressed {
        o.pressed_at = Some(pos);
        o.injected.push(egui::Event::PointerMoved(pos));
        eprintln!("demo: click {label} at {:.0},{:.0}", pos.x, pos.y);
    }
    o.injected.push(egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    });
    Ok(())
}

/// The key a `--key-script` character stands for.
pub(super) fn script_key(c: char) -> Option<KeyCode> {
    use KeyCode as K;
    const LETTERS: [KeyCode; 26] = [
        K::KeyA,
        K::KeyB,
        K::KeyC,
        K::KeyD,
        K::KeyE,
        K::KeyF,
        K::KeyG,
        K::KeyH,
        K::KeyI,
        K::KeyJ,
        K::KeyK,
        K::KeyL,
        K::KeyM,
        K::KeyN,
        K::KeyO,
        K::KeyP,
        K::KeyQ,
        K::KeyR,
        K::KeyS,
        K::KeyT,
        K::KeyU,
        K::KeyV,
        K::KeyW,
        K::KeyX,
        K::KeyY,
        K::KeyZ,
    ];
    const DIGITS: [KeyCode; 10] =
        [K::Digit0, K::Digit1, K::Digit2, K::Digit3, K::Digit4, K::Digit5, K::Digit6, K::Digit7, K::Digit8, K::Digit9];
    match c {
        'A'..='Z' => Some(LETTERS[c as usize - 'A' as usize]),
        '0'..='9' => Some(DIGITS[c as usize - '0' as usize]),
        '-' => Some(K::Minus),
        '!' => Some(K::F1),
        '[' => Some(K::BracketLeft),
        ']' => Some(K::BracketRight),
        _ => None,
    }
}
