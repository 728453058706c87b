//! The keyboard as an input device, in raw terminal mode (crossterm).
//!
//! Keys: `w`/`s` ±x, `a`/`d` ±y, `r`/`f` ±z (arrow keys: x and y), space toggles the gripper,
//! `Esc` or `q` (or Ctrl-C, which raw mode turns into a key) ends the session. A key moves the
//! hand while it is held. Terminals that report key releases (the kitty keyboard protocol) say
//! exactly when; the others send only presses and auto-repeats, so there a key counts as held
//! until [`HOLD_WITHOUT_RELEASES`] after its last press or repeat (longer than the usual
//! auto-repeat delay, so a held key does not stutter, at the cost of a short run-on after it is let
//! go). A reader thread takes events from the terminal and hands them over a bounded channel;
//! the device's poll only drains that channel, so the control thread never waits for the
//! terminal.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError, sync_channel};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use crossterm::event::{
    Event, KeyCode, KeyEvent, KeyEventKind, KeyModifiers, KeyboardEnhancementFlags,
    PopKeyboardEnhancementFlags, PushKeyboardEnhancementFlags,
};
use goalfilter_core::{DeviceView, Gripper, HumanInput, InputDevice, Twist};
use nalgebra::Vector3;

/// Speed of one axis while its key is held.
pub(crate) const KEY_SPEED_M_PER_S: f64 = 0.1;
/// Without release events, how long a press (or auto-repeat) holds its key down.
pub(crate) const HOLD_WITHOUT_RELEASES: Duration = Duration::from_millis(600);

/// What a key does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum KeyAction {
    /// Move along an axis (0 x, 1 y, 2 z) in a direction (±1).
    Move { axis: usize, sign: i8 },
    /// Open a closed gripper, close an open one.
    ToggleGripper,
    /// End the session.
    Quit,
}

/// The key map.
pub(crate) fn action_of(key: &KeyEvent) -> Option<KeyAction> {
    if key.modifiers.contains(KeyModifiers::CONTROL) && key.code == KeyCode::Char('c') {
        return Some(KeyAction::Quit);
    }
    let mv = |axis, sign| Some(KeyAction::Move { axis, sign });
    match key.code {
        KeyCode::Char('w') | KeyCode::Up => mv(0, 1),
        KeyCode::Char('s') | KeyCode::Down => mv(0, -1),
        KeyCode::Char('a') | KeyCode::Left => mv(1, 1),
        KeyCode::Char('d') | KeyCode::Right => mv(1, -1),
        KeyCode::Char('r') => mv(2, 1),
        KeyCode::Char('f') => mv(2, -1),
        KeyCode::Char(' ') => Some(KeyAction::ToggleGripper),
        KeyCode::Esc | KeyCode::Char('q') => Some(KeyAction::Quit),
        _ => None,
    }
}

/// Whether a key is down.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Key {
    /// Not pressed, or released.
    Up,
    /// Pressed, until its release is reported.
    Down,
    /// Pressed, counted as down until then (terminals without release reports).
    DownUntil(Duration),
}

/// The keys held and the gripper, from key events stamped with the session's time.
#[derive(Debug, Clone)]
pub(crate) struct KeyboardState {
    /// Per axis and direction (`[axis][0]` plus, `[axis][1]` minus).
    held: [[Key; 2]; 3],
    gripper: Gripper,
    quit: bool,
    releases: bool,
}

impl KeyboardState {
    /// Nothing held, gripper open; `releases`: the terminal reports key releases.
    pub(crate) fn new(releases: bool) -> Self {
        Self {
            held: [[Key::Up; 2]; 3],
            gripper: Gripper::Open,
            quit: false,
            releases,
        }
    }

    /// One key event at session time `now`.
    pub(crate) fn on_key(&mut self, key: &KeyEvent, now: Duration) {
        let Some(action) = action_of(key) else {
            return;
        };
        let pressed = matches!(key.kind, KeyEventKind::Press | KeyEventKind::Repeat);
        match action {
            KeyAction::Move { axis, sign } => {
                let slot = &mut self.held[axis][usize::from(sign < 0)];
                *slot = if !pressed {
                    Key::Up
                } else if self.releases {
                    Key::Down
                } else {
                    Key::DownUntil(now + HOLD_WITHOUT_RELEASES)
                };
            }
            KeyAction::ToggleGripper if key.kind == KeyEventKind::Press => {
                self.gripper = match self.gripper {
                    Gripper::Open => Gripper::Closed,
                    Gripper::Closed => Gripper::Open,
                };
            }
            KeyAction::ToggleGripper => {}
            KeyAction::Quit => self.quit = true,
        }
    }

    /// The human's input at `now`.
    pub(crate) fn input(&self, now: Duration) -> HumanInput {
        let mut v = Vector3::zeros();
        for (axis, dirs) in self.held.iter().enumerate() {
            for (d, slot) in dirs.iter().enumerate() {
                let down = match *slot {
                    Key::Up => false,
                    Key::Down => true,
                    Key::DownUntil(until) => now < until,
                };
                if down {
                    v[axis] += if d == 0 { 1.0 } else { -1.0 } * KEY_SPEED_M_PER_S;
                }
            }
        }
        HumanInput {
            t: now,
            twist: Twist {
                linear_m_per_s: v,
                angular_rad_per_s: Vector3::zeros(),
            },
            gripper: self.gripper,
        }
    }

    /// Quit was pressed.
    pub(crate) fn quit(&self) -> bool {
        self.quit
    }
}

/// Raw mode (and the release reports, where the terminal has them) for as long as it lives.
pub(crate) struct RawTerminal {
    enhanced: bool,
    stop: Arc<AtomicBool>,
}

impl Drop for RawTerminal {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if self.enhanced {
            let _ = crossterm::execute!(std::io::stderr(), PopKeyboardEnhancementFlags);
        }
        let _ = crossterm::terminal::disable_raw_mode();
    }
}

/// The keyboard device: drains what the reader thread sends.
pub(crate) struct Keyboard {
    events: Receiver<KeyEvent>,
    state: KeyboardState,
    gone: bool,
}

/// Puts the terminal in raw mode and starts the reader thread.
///
/// # Errors
/// When standard input is not a terminal or raw mode cannot be entered.
pub(crate) fn open() -> Result<(Keyboard, RawTerminal)> {
    use std::io::IsTerminal as _;
    if !std::io::stdin().is_terminal() {
        bail!("--user keyboard needs a terminal on standard input");
    }
    crossterm::terminal::enable_raw_mode().context("cannot put the terminal in raw mode")?;
    let enhanced = crossterm::terminal::supports_keyboard_enhancement().unwrap_or(false)
        && crossterm::execute!(
            std::io::stderr(),
            PushKeyboardEnhancementFlags(KeyboardEnhancementFlags::REPORT_EVENT_TYPES)
        )
        .is_ok();
    let stop = Arc::new(AtomicBool::new(false));
    let (tx, rx) = sync_channel::<KeyEvent>(64);
    let terminal = RawTerminal {
        enhanced,
        stop: Arc::clone(&stop),
    };
    std::thread::Builder::new()
        .name("goalfilter-keyboard".to_owned())
        .spawn(move || read_keys(&tx, &stop))
        .context("cannot start the keyboard reader")?;
    Ok((
        Keyboard {
            events: rx,
            state: KeyboardState::new(enhanced),
            gone: false,
        },
        terminal,
    ))
}

fn read_keys(tx: &SyncSender<KeyEvent>, stop: &AtomicBool) {
    while !stop.load(Ordering::Relaxed) {
        match crossterm::event::poll(Duration::from_millis(50)) {
            Ok(true) => {}
            Ok(false) => continue,
            Err(_) => return,
        }
        match crossterm::event::read() {
            // A full channel drops the key: the session is behind by 64 keys already.
            Ok(Event::Key(key)) => {
                if let Err(std::sync::mpsc::TrySendError::Disconnected(_)) = tx.try_send(key) {
                    return;
                }
            }
            Ok(_) => {}
            Err(_) => return,
        }
    }
}

impl<W: ?Sized> InputDevice<W> for Keyboard {
    fn name(&self) -> &'static str {
        "keyboard"
    }

    fn poll(&mut self, view: &DeviceView<'_, W>) -> Option<HumanInput> {
        loop {
            match self.events.try_recv() {
                Ok(key) => self.state.on_key(&key, view.now),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    // The terminal is gone: no more input (the safety layer stops the arm).
                    self.gone = true;
                    return None;
                }
            }
        }
        Some(self.state.input(view.now))
    }

    fn finished(&self) -> bool {
        self.gone || self.state.quit()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(code: KeyCode, kind: KeyEventKind) -> KeyEvent {
        KeyEvent::new_with_kind(code, KeyModifiers::NONE, kind)
    }

    fn ms(t: u64) -> Duration {
        Duration::from_millis(t)
    }

    #[test]
    fn keys_map_to_axes_the_gripper_and_quit() {
        let cases = [
            (KeyCode::Char('w'), KeyAction::Move { axis: 0, sign: 1 }),
            (KeyCode::Down, KeyAction::Move { axis: 0, sign: -1 }),
            (KeyCode::Char('a'), KeyAction::Move { axis: 1, sign: 1 }),
            (KeyCode::Right, KeyAction::Move { axis: 1, sign: -1 }),
            (KeyCode::Char('r'), KeyAction::Move { axis: 2, sign: 1 }),
            (KeyCode::Char('f'), KeyAction::Move { axis: 2, sign: -1 }),
            (KeyCode::Char(' '), KeyAction::ToggleGripper),
            (KeyCode::Esc, KeyAction::Quit),
        ];
        for (code, want) in cases {
            assert_eq!(action_of(&key(code, KeyEventKind::Press)), Some(want));
        }
        assert_eq!(
            action_of(&key(KeyCode::Char('x'), KeyEventKind::Press)),
            None
        );
        let ctrl_c = KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL);
        assert_eq!(action_of(&ctrl_c), Some(KeyAction::Quit));
    }

    #[test]
    fn with_releases_a_key_moves_exactly_while_held_and_opposites_cancel() {
        let mut k = KeyboardState::new(true);
        k.on_key(&key(KeyCode::Char('w'), KeyEventKind::Press), ms(0));
        k.on_key(&key(KeyCode::Char('r'), KeyEventKind::Press), ms(0));
        let v = k.input(ms(5000)).twist.linear_m_per_s;
        assert_eq!(v, Vector3::new(0.1, 0.0, 0.1));
        k.on_key(&key(KeyCode::Char('s'), KeyEventKind::Press), ms(10));
        assert_eq!(k.input(ms(20)).twist.linear_m_per_s.x, 0.0);
        k.on_key(&key(KeyCode::Char('w'), KeyEventKind::Release), ms(30));
        k.on_key(&key(KeyCode::Char('r'), KeyEventKind::Release), ms(30));
        assert_eq!(
            k.input(ms(40)).twist.linear_m_per_s,
            Vector3::new(-0.1, 0.0, 0.0)
        );
        k.on_key(&key(KeyCode::Char('s'), KeyEventKind::Release), ms(50));
        assert_eq!(k.input(ms(60)).twist, Twist::ZERO);
    }

    #[test]
    fn without_releases_a_key_holds_until_its_repeats_stop() {
        let mut k = KeyboardState::new(false);
        k.on_key(&key(KeyCode::Char('a'), KeyEventKind::Press), ms(0));
        // The auto-repeat delay (about 500 ms) does not stutter.
        assert_eq!(k.input(ms(500)).twist.linear_m_per_s.y, 0.1);
        k.on_key(&key(KeyCode::Char('a'), KeyEventKind::Repeat), ms(550));
        assert_eq!(k.input(ms(1100)).twist.linear_m_per_s.y, 0.1);
        // 600 ms after the last repeat it is let go.
        assert_eq!(k.input(ms(1150)).twist, Twist::ZERO);
    }

    #[test]
    fn space_toggles_the_gripper_once_per_press_and_quit_finishes() {
        let mut k = KeyboardState::new(false);
        let space = |kind| key(KeyCode::Char(' '), kind);
        k.on_key(&space(KeyEventKind::Press), ms(0));
        assert_eq!(k.input(ms(1)).gripper, Gripper::Closed);
        k.on_key(&space(KeyEventKind::Repeat), ms(2));
        k.on_key(&space(KeyEventKind::Release), ms(3));
        assert_eq!(k.input(ms(4)).gripper, Gripper::Closed);
        k.on_key(&space(KeyEventKind::Press), ms(5));
        assert_eq!(k.input(ms(6)).gripper, Gripper::Open);
        assert!(!k.quit());
        k.on_key(&key(KeyCode::Char('q'), KeyEventKind::Press), ms(7));
        assert!(k.quit());
    }
}
