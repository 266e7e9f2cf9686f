//! How many simulation frames the viewer steps per picture.
//!
//! In real time ([`Pace::RealTime`]) a picture steps the frames the wall clock
//! owes since the clock started ("fix your timestep"): simulated time keeps up
//! with wall time however long a picture takes to draw, as a game engine
//! steps cloth. A picture stops stepping once it has spent
//! [`STEP_BUDGET_S`] on it, and a debt it did not pay is dropped instead of
//! carried: a scene slower than real time then runs as fast as it can while
//! the window still answers the mouse (the title shows a factor below 1),
//! instead of each picture taking longer than the last.

/// Simulation frames per picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Pace {
    /// The frames the wall clock owes (see the module docs).
    #[default]
    RealTime,
    /// One frame per picture, as fast as both go: the paper's frame per
    /// picture, and the same pictures on every machine (tests, screenshots).
    EveryPicture,
}

/// Stepping time after which a picture is drawn even if the clock owes more frames.
pub const STEP_BUDGET_S: f64 = 0.05;

/// The real-time clock: frames stepped since it started at `t0`.
#[derive(Debug, Clone)]
pub struct Pacer {
    pace: Pace,
    frame_s: f64,
    t0: Option<f64>,
    stepped: u64,
}

impl Pacer {
    /// A clock for simulation frames of `frame_s` seconds.
    pub fn new(pace: Pace, frame_s: f64) -> Self {
        Self { pace, frame_s, t0: None, stepped: 0 }
    }

    /// Starts the clock again at the next picture: after a pause, a reset, a
    /// new solver (whose frame may differ: `frame_s`).
    pub fn restart(&mut self, frame_s: f64) {
        self.frame_s = frame_s;
        self.t0 = None;
        self.stepped = 0;
    }

    /// The frames owed at wall time `now_s` (any monotonic clock, in s); the
    /// first picture after a (re)start owes one.
    pub fn owed(&mut self, now_s: f64) -> u64 {
        match self.pace {
            Pace::EveryPicture => 1,
            Pace::RealTime => {
                let t0 = *self.t0.get_or_insert(now_s - self.frame_s);
                (((now_s - t0) / self.frame_s).floor() as u64).saturating_sub(self.stepped)
            }
        }
    }

    /// `stepped` of the `owed` frames were stepped by wall time `now_s`; the rest are forgiven.
    pub fn record(&mut self, now_s: f64, owed: u64, stepped: u64) {
        self.stepped += stepped;
        if stepped < owed {
            self.t0 = Some(now_s - self.stepped as f64 * self.frame_s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const F: f64 = 1.0 / 64.0; // exact in binary: the frame counts below are exact

    #[test]
    fn a_fast_simulation_steps_what_the_clock_owes_and_no_more() {
        let mut p = Pacer::new(Pace::RealTime, F);
        assert_eq!(p.owed(10.0), 1, "the first picture steps one frame");
        p.record(10.0, 1, 1);
        // Pictures faster than a frame: nothing owed until the next frame's time.
        assert_eq!(p.owed(10.0 + 0.5 * F), 0);
        assert_eq!(p.owed(10.0 + F), 1);
        p.record(10.0 + F, 1, 1);
        // A slow picture (three frames long): three frames at once.
        assert_eq!(p.owed(10.0 + 4.0 * F), 3);
        p.record(10.0 + 4.0 * F, 3, 3);
        // Over 1 s of wall time the clock asks for 64 frames in all.
        let total = 5 + p.owed(11.0);
        assert_eq!(total, 65, "frames from t = 10 s (one ahead) to 11 s");
    }

    #[test]
    fn an_unpaid_debt_is_forgiven_not_carried() {
        let mut p = Pacer::new(Pace::RealTime, F);
        let first = p.owed(0.0);
        p.record(0.0, first, 1);
        // The simulation managed 2 of the 10 frames owed: the rest is dropped,
        let owed = p.owed(10.0 * F);
        assert_eq!(owed, 10);
        p.record(10.0 * F, owed, 2);
        // so one frame later one frame is owed, not nine.
        assert_eq!(p.owed(11.0 * F), 1);
    }

    #[test]
    fn restart_forgets_the_clock_and_every_picture_steps_one() {
        let mut p = Pacer::new(Pace::RealTime, F);
        let first = p.owed(0.0);
        p.record(0.0, first, 1);
        p.restart(2.0 * F);
        assert_eq!(p.owed(100.0), 1, "a pause does not leave a debt");
        let mut e = Pacer::new(Pace::EveryPicture, F);
        assert_eq!((e.owed(0.0), e.owed(0.0), e.owed(100.0)), (1, 1, 1));
    }
}
