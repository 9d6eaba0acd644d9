//! Every key and mouse binding of the editor, in one table. The shortcuts
//! are dispatched from it (`app/commands.rs`), the help overlay (`?` or F1)
//! and the tooltips are written from it, and README.md's list of controls
//! is checked against it (the test at the end: run it with
//! `UPDATE_README=1` to rewrite that list).
//!
//! A new key goes here, with its [`Action`]; what the action does goes in
//! `App::perform`.

use eframe::egui::{Key, KeyboardShortcut, Modifiers};

/// Something a key does (also reachable from a button, for most).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Action {
    Open,
    ExportObj,
    SaveScene,
    ExportPng,
    Undo,
    Redo,
    SelectAll,
    DeleteSelection,
    Escape,
    Fit,
    ToggleWireframe,
    ToggleHelp,
    KindPosition,
    KindAdvanced,
    KindBend,
    StarchTool,
    ToggleDistortion,
    CycleMode,
    DensityDown,
    DensityUp,
    MaskTool,
    PlayPause,
    Record,
    AddKey,
    Rewind,
    ExportGif,
    ExportGltf,
    ExportPngFrames,
    ExportObjFrames,
    ToggleOnionSkins,
}

/// The heading a binding is listed under.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Group {
    Canvas,
    File,
    Edit,
    View,
    Picture,
    Animation,
}

impl Group {
    /// Every group, in the order they are listed.
    pub const ALL: [Self; 6] = [Self::Canvas, Self::File, Self::Edit, Self::View, Self::Picture, Self::Animation];

    pub fn title(self) -> &'static str {
        match self {
            Self::Canvas => "Canvas",
            Self::File => "Files",
            Self::Edit => "Pins and undo",
            Self::View => "View",
            Self::Picture => "Pictures",
            Self::Animation => "Animation",
        }
    }
}

/// Keys and what they do.
#[derive(Debug)]
pub(crate) struct Binding {
    pub action: Action,
    pub group: Group,
    /// Any of these does it (the first is the one shown in tooltips first).
    pub keys: &'static [KeyboardShortcut],
    pub description: &'static str,
}

/// A mouse, touch or drop gesture and what it does (handled by the canvas
/// and the timeline track, not dispatched from here).
#[derive(Debug)]
pub(crate) struct PointerBinding {
    pub group: Group,
    pub input: &'static str,
    pub description: &'static str,
}

const fn plain(key: Key) -> KeyboardShortcut {
    KeyboardShortcut::new(Modifiers::NONE, key)
}

const fn shift(key: Key) -> KeyboardShortcut {
    KeyboardShortcut::new(Modifiers::SHIFT, key)
}

/// Ctrl, or Cmd on macOS.
const fn command(key: Key) -> KeyboardShortcut {
    KeyboardShortcut::new(Modifiers::COMMAND, key)
}

const fn command_shift(key: Key) -> KeyboardShortcut {
    KeyboardShortcut::new(Modifiers::COMMAND.plus(Modifiers::SHIFT), key)
}

/// The key bindings, in the order they are listed.
pub(crate) const BINDINGS: &[Binding] = &[
    Binding {
        action: Action::Open,
        group: Group::File,
        keys: &[command(Key::O)],
        description: "open a mesh (.obj with its .mtl and texture), a picture or a scene",
    },
    Binding {
        action: Action::ExportObj,
        group: Group::File,
        keys: &[command(Key::S)],
        description: "export the deformed mesh as OBJ",
    },
    Binding {
        action: Action::SaveScene,
        group: Group::File,
        keys: &[command_shift(Key::S)],
        description: "save the scene (.arap.json: mesh, texture, pins, key frames, view)",
    },
    Binding {
        action: Action::ExportPng,
        group: Group::File,
        keys: &[command(Key::E)],
        description: "export the deformed picture as PNG, at the picture's size (picture documents)",
    },
    Binding { action: Action::Undo, group: Group::Edit, keys: &[command(Key::Z)], description: "undo" },
    Binding {
        action: Action::Redo,
        group: Group::Edit,
        keys: &[command_shift(Key::Z), command(Key::Y)],
        description: "redo",
    },
    Binding {
        action: Action::SelectAll,
        group: Group::Edit,
        keys: &[command(Key::A)],
        description: "select every pin",
    },
    Binding {
        action: Action::DeleteSelection,
        group: Group::Edit,
        keys: &[plain(Key::Delete), plain(Key::Backspace)],
        description: "remove the selected key frame, else the selected pins",
    },
    Binding {
        action: Action::Escape,
        group: Group::Edit,
        keys: &[plain(Key::Escape)],
        description: "cancel the picture meshing or mesh preparation under way, else clear the selection",
    },
    Binding {
        action: Action::KindPosition,
        group: Group::Edit,
        keys: &[plain(Key::P)],
        description: "position pins: the selected pins and those added next hold their point (a filled dot)",
    },
    Binding {
        action: Action::KindAdvanced,
        group: Group::Edit,
        keys: &[plain(Key::A)],
        description: "advanced pins: hold their point and turn and scale the mesh around it (a dot in a ring)",
    },
    Binding {
        action: Action::KindBend,
        group: Group::Edit,
        keys: &[plain(Key::B)],
        description: "bend pins: turn and scale the mesh around them and go where it takes them (a hollow dot)",
    },
    Binding {
        action: Action::StarchTool,
        group: Group::Edit,
        keys: &[plain(Key::S)],
        description: "the starch brush on or off: painted parts stay stiff while the rest bends",
    },
    Binding {
        action: Action::Fit,
        group: Group::View,
        keys: &[plain(Key::F)],
        description: "fit the mesh to the view",
    },
    Binding {
        action: Action::ToggleWireframe,
        group: Group::View,
        keys: &[plain(Key::W)],
        description: "show or hide the wireframe",
    },
    Binding {
        action: Action::ToggleOnionSkins,
        group: Group::View,
        keys: &[plain(Key::O)],
        description: "onion skins on or off: the key frames before (red) and after (blue) the cursor, faintly, \
                      while scrubbing, paused or recording",
    },
    Binding {
        action: Action::ToggleDistortion,
        group: Group::View,
        keys: &[plain(Key::D)],
        description: "colour the triangles by how much they are stretched; flipped ones in magenta",
    },
    Binding {
        action: Action::CycleMode,
        group: Group::View,
        keys: &[plain(Key::M)],
        description: "next mode: Normal, Rigid (parts keep their shape), Distort (parts may grow and shrink)",
    },
    Binding {
        action: Action::ToggleHelp,
        group: Group::View,
        keys: &[plain(Key::Questionmark), plain(Key::F1)],
        description: "show or hide the list of controls",
    },
    Binding {
        action: Action::DensityDown,
        group: Group::Picture,
        keys: &[plain(Key::OpenBracket)],
        description: "remesh the picture at a lower density, keeping the pins",
    },
    Binding {
        action: Action::DensityUp,
        group: Group::Picture,
        keys: &[plain(Key::CloseBracket)],
        description: "remesh the picture at a higher density, keeping the pins",
    },
    Binding {
        action: Action::MaskTool,
        group: Group::Picture,
        keys: &[plain(Key::C)],
        description: "the mask tool on or off: the picture's silhouette with its background choice, threshold, \
                      brush (add / remove) and cut, each correction remeshing and keeping the pins",
    },
    Binding {
        action: Action::PlayPause,
        group: Group::Animation,
        keys: &[plain(Key::Space)],
        description: "play or pause",
    },
    Binding {
        action: Action::Record,
        group: Group::Animation,
        keys: &[plain(Key::R)],
        description: "record on or off: while on, dragging pins is sampled into key frames at the frame rate",
    },
    Binding {
        action: Action::AddKey,
        group: Group::Animation,
        keys: &[plain(Key::K)],
        description: "add a key frame of the pins at the time cursor",
    },
    Binding {
        action: Action::Rewind,
        group: Group::Animation,
        keys: &[plain(Key::Home)],
        description: "back to the start",
    },
    Binding {
        action: Action::ExportGif,
        group: Group::Animation,
        keys: &[plain(Key::G)],
        description: "export the animation as an animated GIF",
    },
    Binding {
        action: Action::ExportGltf,
        group: Group::Animation,
        keys: &[shift(Key::G)],
        description: "export the animation as glTF (.glb: the mesh, its picture and one morph target per frame)",
    },
    Binding {
        action: Action::ExportPngFrames,
        group: Group::Animation,
        keys: &[shift(Key::P)],
        description: "export the animation as a ZIP of PNG frames",
    },
    Binding {
        action: Action::ExportObjFrames,
        group: Group::Animation,
        keys: &[shift(Key::O)],
        description: "export the animation as a ZIP of OBJ frames (the deformed mesh of each frame)",
    },
];

/// The mouse, touch and drop gestures, in the order they are listed.
pub(crate) const POINTER: &[PointerBinding] = &[
    PointerBinding {
        group: Group::Canvas,
        input: "click on the mesh",
        description: "add a pin there (on a vertex when within a few pixels of one); keep the button down to drag it",
    },
    PointerBinding {
        group: Group::Canvas,
        input: "drag a pin",
        description: "move it, and every other selected pin with it",
    },
    PointerBinding {
        group: Group::Canvas,
        input: "Shift-click a pin",
        description: "add it to or remove it from the selection",
    },
    PointerBinding {
        group: Group::Canvas,
        input: "Shift-drag on empty space",
        description: "select the pins in a box",
    },
    PointerBinding {
        group: Group::Canvas,
        input: "drag the ring of a selected advanced or bend pin",
        description: "turn the pin, and the mesh around it; with Shift, scale it",
    },
    PointerBinding {
        group: Group::Canvas,
        input: "drag a bend pin",
        description: "turn it like a dial: left turns counter-clockwise, right clockwise; hold Shift during the drag to scale it (up: larger) \
                      (a bend pin has no position of its own: the other pins move it)",
    },
    PointerBinding {
        group: Group::Canvas,
        input: "right-click a pin",
        description: "its menu: kind, reset rotation and scale, remove",
    },
    PointerBinding { group: Group::Canvas, input: "Alt-click a pin", description: "remove it" },
    PointerBinding {
        group: Group::Canvas,
        input: "drag with the starch brush",
        description: "paint starch (with Alt, erase); the stroke is one undo step",
    },
    PointerBinding {
        group: Group::Canvas,
        input: "drag with the mask tool",
        description: "add to the silhouette or remove from it (with Alt, the other), or draw a cut between parts \
                      that touch; each stroke is one undo step",
    },
    PointerBinding {
        group: Group::Canvas,
        input: "drag on empty space, or with the middle button",
        description: "pan",
    },
    PointerBinding { group: Group::Canvas, input: "wheel or pinch", description: "zoom" },
    PointerBinding { group: Group::Canvas, input: "two fingers", description: "pan and zoom" },
    PointerBinding {
        group: Group::Canvas,
        input: "drop files",
        description: "open an .obj (with its .mtl and texture), a picture (meshed by its opaque region) or a scene; \
                      a picture dropped on a mesh with texture coordinates but no texture becomes its texture",
    },
    PointerBinding { group: Group::Animation, input: "drag on the track", description: "scrub" },
    PointerBinding { group: Group::Animation, input: "drag a key marker", description: "move the key frame in time" },
];

/// Rules the help overlay states under a group's bindings.
pub(crate) fn notes(group: Group) -> &'static [&'static str] {
    match group {
        Group::Animation => {
            &["A pin added after key frames exist joins every key, where its point is in that key's pose; \
             a removed pin leaves every key."]
        }
        _ => &[],
    }
}

/// The binding of `action`.
pub(crate) fn binding(action: Action) -> Option<&'static Binding> {
    BINDINGS.iter().find(|b| b.action == action)
}

/// How many of Ctrl/Cmd, Shift and Alt a shortcut asks for.
fn modifier_count(m: Modifiers) -> usize {
    usize::from(m.command || m.ctrl || m.mac_cmd) + usize::from(m.shift) + usize::from(m.alt)
}

/// Every `(action, shortcut)` of [`BINDINGS`] in the order the shortcuts are
/// tried: those with more modifiers first, because egui matches a shortcut
/// also when an extra Shift or Alt is held (Ctrl+Z would take Ctrl+Shift+Z).
pub(crate) fn dispatch_order() -> &'static [(Action, KeyboardShortcut)] {
    static ORDER: std::sync::OnceLock<Vec<(Action, KeyboardShortcut)>> = std::sync::OnceLock::new();
    ORDER.get_or_init(|| {
        let mut order: Vec<(Action, KeyboardShortcut)> =
            BINDINGS.iter().flat_map(|b| b.keys.iter().map(|&k| (b.action, k))).collect();
        order.sort_by_key(|(_, k)| std::cmp::Reverse(modifier_count(k.modifiers)));
        order
    })
}

/// A shortcut as people write it: `Ctrl+Shift+Z` (`Cmd+Shift+Z` on macOS).
pub(crate) fn shortcut_label(shortcut: &KeyboardShortcut, mac: bool) -> String {
    let m = shortcut.modifiers;
    let mut parts: Vec<&str> = Vec::new();
    if m.command || m.mac_cmd {
        parts.push(if mac { "Cmd" } else { "Ctrl" });
    } else if m.ctrl {
        parts.push("Ctrl");
    }
    if m.alt {
        parts.push(if mac { "Option" } else { "Alt" });
    }
    if m.shift {
        parts.push("Shift");
    }
    parts.push(shortcut.logical_key.symbol_or_name());
    parts.join("+")
}

/// All keys of a binding: `Ctrl+Shift+Z or Ctrl+Y`.
pub(crate) fn keys_label(binding: &Binding, mac: bool) -> String {
    binding.keys.iter().map(|k| shortcut_label(k, mac)).collect::<Vec<_>>().join(" or ")
}

/// A tooltip for the button of `action`: its description and its keys.
pub(crate) fn tooltip(action: Action, mac: bool) -> String {
    let Some(b) = binding(action) else { return String::new() };
    let mut text = b.description.to_string();
    if let Some(first) = text.get_mut(0..1) {
        first.make_ascii_uppercase();
    }
    format!("{text} - {}", keys_label(b, mac))
}

/// The controls as the Markdown table README.md shows (keys as on Linux and
/// Windows).
#[cfg(test)]
fn markdown_table() -> String {
    let cell = |s: &str| s.replace('|', "\\|");
    let mut out = String::from("| | Keys or mouse | What it does |\n| --- | --- | --- |\n");
    for group in Group::ALL {
        let pointer = POINTER.iter().filter(|p| p.group == group).map(|p| (p.input.to_string(), p.description));
        let keys = BINDINGS.iter().filter(|b| b.group == group).map(|b| (keys_label(b, false), b.description));
        for (input, description) in pointer.chain(keys) {
            out.push_str(&format!("| {} | {} | {} |\n", group.title(), cell(&input), cell(description)));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_action_has_one_binding_and_keys() {
        for b in BINDINGS {
            assert!(!b.keys.is_empty(), "{:?} has no key", b.action);
            assert_eq!(BINDINGS.iter().filter(|o| o.action == b.action).count(), 1, "{:?} is bound twice", b.action);
        }
    }

    /// A shortcut tried after another that matches the same press would
    /// never fire: no binding may be shadowed.
    #[test]
    fn no_shortcut_is_shadowed() {
        let order = dispatch_order();
        for (j, (later, k)) in order.iter().enumerate() {
            for (earlier, e) in &order[..j] {
                let taken = e.logical_key == k.logical_key && k.modifiers.matches_logically(e.modifiers);
                assert!(
                    !taken || earlier == later,
                    "{} ({later:?}) is taken by {} ({earlier:?}) first",
                    shortcut_label(k, false),
                    shortcut_label(e, false)
                );
            }
        }
    }

    #[test]
    fn labels() {
        let redo = binding(Action::Redo).unwrap();
        assert_eq!(keys_label(redo, false), "Ctrl+Shift+Z or Ctrl+Y");
        assert_eq!(keys_label(redo, true), "Cmd+Shift+Z or Cmd+Y");
        assert_eq!(keys_label(binding(Action::DensityDown).unwrap(), false), "[");
        assert_eq!(keys_label(binding(Action::ToggleHelp).unwrap(), false), "? or F1");
        assert_eq!(tooltip(Action::Undo, false), "Undo - Ctrl+Z");
    }

    const BEGIN: &str = "<!-- controls: begin (generated from crates/arap-editor/src/keys.rs) -->";
    const END: &str = "<!-- controls: end -->";

    /// README.md lists the controls between the markers exactly as
    /// [`markdown_table`] writes them.
    #[test]
    fn readme_lists_the_controls_of_the_table() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md");
        let readme = std::fs::read_to_string(path).expect("README.md");
        let (Some(begin), Some(end)) = (readme.find(BEGIN), readme.find(END)) else {
            panic!(
                "README.md has no controls list: put the lines\n{BEGIN}\n{END}\nwhere it goes, then run this test with UPDATE_README=1"
            );
        };
        let start = begin + BEGIN.len() + 1;
        let listed = readme.get(start..end).unwrap_or_default();
        let table = markdown_table();
        if listed == table {
            return;
        }
        if std::env::var_os("UPDATE_README").is_some() {
            let updated = format!("{}{table}{}", &readme[..start], &readme[end..]);
            std::fs::write(path, updated).expect("cannot write README.md");
            return;
        }
        panic!(
            "README.md's controls differ from the table in crates/arap-editor/src/keys.rs; rewrite them with\n  \
             UPDATE_README=1 cargo test -p arap-editor readme_lists_the_controls\n\
             --- README.md\n{listed}--- keys.rs\n{table}"
        );
    }
}
