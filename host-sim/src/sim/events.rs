//! The event schedule: what changes in the loop's surroundings, and before which period.
//!
//! Before each period `k` the loop asks its schedule (`E: Event`) what changes, handing it
//! the plant's mechanical state at the period start; every [`Change`] the schedule emits is
//! applied at once, in the order emitted, before the period runs. A scenario's schedule
//! ([`Schedule`], from [`schedule`]) holds its obstacle window ([`ObstacleWindow`]), its
//! mode switch ([`ModeSwitch`]) and its hand catch ([`Catch`]), asked in that order.
//!
//! Events are static types: tuples of events and `Option<E>` are events too, so an unused
//! event costs a branch per period. A new event (a wing fault, a catch) is one new type
//! implementing [`Event`], one more element of [`Schedule`] and its line in [`schedule`];
//! if it acts on something no [`Change`] reaches yet, one new variant there and its line in
//! the loop's `apply`.

use dsa_core::controller::Mode;

use crate::config::scenario::Scenario;
use crate::plant::contact::Obstacle;
use crate::plant::hold::Hold;
use crate::plant::wing::{Load, MechState};

/// One change an event makes before a period.
// `Load` carries the cage's fixed-capacity pole stops inline (no allocation per period);
// a change is emitted a few times per run, not per step.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Change {
    /// Attach this external load to the shaft from now on.
    Load(Load),
    /// Switch the controller's mode (filter state kept).
    Mode(Mode),
    /// Hold the shaft with a hand from now on, or free it (`None`); on top of the load.
    Hold(Option<Hold>),
}

/// Something that may change the loop's surroundings before a period.
pub trait Event {
    /// Before period `k`, with the plant's mechanical state at its start: emit every change
    /// due now through `emit`.
    fn before_period<F: FnMut(Change)>(&mut self, k: u64, state: &MechState, emit: &mut F);
}

/// No events.
impl Event for () {
    #[inline]
    fn before_period<F: FnMut(Change)>(&mut self, _: u64, _: &MechState, _: &mut F) {}
}

/// An event the scenario may not have.
impl<E: Event> Event for Option<E> {
    #[inline]
    fn before_period<F: FnMut(Change)>(&mut self, k: u64, state: &MechState, emit: &mut F) {
        if let Some(e) = self {
            e.before_period(k, state, emit);
        }
    }
}

macro_rules! tuple_event {
    ($($name:ident $idx:tt),+) => {
        /// Several events, asked in order.
        impl<$($name: Event),+> Event for ($($name,)+) {
            #[inline]
            fn before_period<F: FnMut(Change)>(&mut self, k: u64, state: &MechState, emit: &mut F) {
                $( self.$idx.before_period(k, state, emit); )+
            }
        }
    };
}

tuple_event!(A 0);
tuple_event!(A 0, B 1);
tuple_event!(A 0, B 1, C 2);
tuple_event!(A 0, B 1, C 2, D 3);

/// The obstacle of `obstacle.*`: put in place from period `on` while the wing is on its
/// free side (φ ≤ φ*), as a hand would; removed at once at period `off`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObstacleWindow {
    /// The obstacle.
    pub obstacle: Obstacle,
    /// First period it may be put in place.
    pub on: u64,
    /// First period it is out again.
    pub off: u64,
    /// Whether it is in place now.
    pub in_place: bool,
}

impl Event for ObstacleWindow {
    #[inline]
    fn before_period<F: FnMut(Change)>(&mut self, k: u64, state: &MechState, emit: &mut F) {
        let free_side = state.phi <= self.obstacle.angle;
        let want = k >= self.on && k < self.off && (self.in_place || free_side);
        if want != self.in_place {
            emit(Change::Load(if want {
                Load::Obstacle(self.obstacle)
            } else {
                Load::Free
            }));
            self.in_place = want;
        }
    }
}

/// The mode switch of `sim.switch_mode` at period `at`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeSwitch {
    /// The period before which the mode switches.
    pub at: u64,
    /// The new mode.
    pub mode: Mode,
}

impl Event for ModeSwitch {
    #[inline]
    fn before_period<F: FnMut(Change)>(&mut self, k: u64, _: &MechState, emit: &mut F) {
        if k == self.at {
            emit(Change::Mode(self.mode));
        }
    }
}

/// The hand catch of `catch.*` (issue 9, the paper's Fig. 1F): from period `on` the wing is
/// held at the angle it has at that period's start ([`Hold::at`]); freed at period `off`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Catch {
    /// The hold (its angle is set when the hand closes).
    pub hold: Hold,
    /// The period before which the hand closes.
    pub on: u64,
    /// The period before which it opens again.
    pub off: u64,
}

impl Event for Catch {
    #[inline]
    fn before_period<F: FnMut(Change)>(&mut self, k: u64, state: &MechState, emit: &mut F) {
        if k == self.on && self.off > self.on {
            emit(Change::Hold(Some(self.hold.at(state.phi))));
        } else if k == self.off && self.off > self.on {
            emit(Change::Hold(None));
        }
    }
}

/// A scenario's events, in the order the loop asks them.
pub type Schedule = (Option<ObstacleWindow>, Option<ModeSwitch>, Option<Catch>);

/// The events of scenario `s` with PWM period `period` (s): each instant becomes the
/// period index nearest to it.
#[must_use]
pub fn schedule(s: &Scenario, period: f64) -> Schedule {
    let at = |t: f64| (t / period).round().max(0.0) as u64;
    let obstacle = s.obstacle_event().map(|(o, on, off)| ObstacleWindow {
        obstacle: o,
        on: at(on),
        off: at(off),
        in_place: false,
    });
    let switch = s
        .mode_switch()
        .map(|(t, m)| ModeSwitch { at: at(t), mode: m });
    let catch = s.catch_event().map(|(hold, on, off)| Catch {
        hold,
        on: at(on),
        off: at(off),
    });
    (obstacle, switch, catch)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn changes<E: Event>(e: &mut E, k: u64, phi: f64) -> Vec<Change> {
        let mut v = Vec::new();
        e.before_period(k, &MechState { phi, omega: 0.0 }, &mut |c| v.push(c));
        v
    }

    #[test]
    fn mode_switch_fires_once_at_its_period() {
        let mut e = ModeSwitch {
            at: 3,
            mode: Mode::Sync,
        };
        let fired: Vec<_> = (0..6).map(|k| changes(&mut e, k, 0.0)).collect();
        assert_eq!(fired[3], [Change::Mode(Mode::Sync)]);
        assert!(fired
            .iter()
            .enumerate()
            .all(|(k, c)| k == 3 || c.is_empty()));
    }

    #[test]
    fn obstacle_waits_for_the_free_side_and_leaves_at_once() {
        let o = Obstacle {
            angle: 0.2,
            stiffness: 1.0,
            damping: 0.0,
        };
        let mut e = ObstacleWindow {
            obstacle: o,
            on: 2,
            off: 5,
            in_place: false,
        };
        let above = o.angle + 0.1;
        assert!(changes(&mut e, 1, 0.0).is_empty(), "before its window");
        assert!(
            changes(&mut e, 2, above).is_empty(),
            "wing on the obstacle's side"
        );
        assert_eq!(changes(&mut e, 3, 0.0), [Change::Load(Load::Obstacle(o))]);
        assert!(changes(&mut e, 4, above).is_empty(), "stays while in place");
        assert_eq!(changes(&mut e, 5, above), [Change::Load(Load::Free)]);
        assert!(changes(&mut e, 6, 0.0).is_empty());
    }

    #[test]
    fn schedule_asks_in_order_and_rounds_instants() {
        let s = Scenario::from_toml_str(
            "[obstacle]\nmode = \"rigid\"\nangle_deg = 10\nt_on_s = 0.001\nt_off_s = 0.002\n\
             [sim]\nswitch_mode = \"sync\"\nswitch_time_s = 0.0012",
        )
        .unwrap();
        let mut sch = schedule(&s, 0.0005);
        assert_eq!(sch.0.map(|o| (o.on, o.off)), Some((2, 4)));
        assert_eq!(sch.1.map(|m| m.at), Some(2));
        let c = changes(&mut sch, 2, -1.0);
        assert!(matches!(
            c[..],
            [Change::Load(Load::Obstacle(_)), Change::Mode(Mode::Sync)]
        ));
        assert!(schedule(&Scenario::defaults(), 0.0005) == (None, None, None));
    }

    #[test]
    fn catch_closes_at_the_current_angle_and_opens() {
        let hold = Hold {
            angle: 0.0,
            stiffness: 1.0,
            damping: 2e-3,
        };
        let mut e = Catch {
            hold,
            on: 2,
            off: 4,
        };
        assert!(changes(&mut e, 1, 0.3).is_empty());
        assert_eq!(changes(&mut e, 2, 0.3), [Change::Hold(Some(hold.at(0.3)))]);
        assert!(changes(&mut e, 3, 0.1).is_empty());
        assert_eq!(changes(&mut e, 4, 0.1), [Change::Hold(None)]);
        assert!(changes(&mut e, 5, 0.1).is_empty());
        let s = Scenario::from_toml_str("[catch]\nt_on_s = 0.001\nt_off_s = 0.002").unwrap();
        assert_eq!(schedule(&s, 0.0005).2.map(|c| (c.on, c.off)), Some((2, 4)));
        assert!(Scenario::from_toml_str("[catch]\nt_on_s = 0.002\nt_off_s = 0.001").is_err());
    }
}
