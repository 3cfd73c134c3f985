//! Connection supervision, sans-IO: which [`LinkState`] the link reports, how long to wait
//! before reopening the port, and what is likely wrong after repeated silent connects.
//!
//! - "Up" means the driver answered on this connection (a Get reply, packet protocols). An
//!   opened port alone proves nothing: a driver at another address, at another baud rate or
//!   with a broken RX wire ignores every frame. Until the first reply the state stays what it
//!   was (`connecting` before the first answer ever, `down` after), so a silent driver does
//!   not flap the state (and the event history) on every reconnect.
//! - The legacy protocol has no read-back: an opened port is reported as `up-unverified`.
//! - After [`NO_REPLY_AFTER_CONNECTS`] connects in a row without a reply the state becomes
//!   `no-reply` and the diagnosis names the address and what to check.
//! - The reconnect delay doubles from `min` to `max` after every session that was not
//!   healthy, and goes back to `min` only after a session that was up for at least the
//!   healthy period: a driver that answers once and then falls silent cannot make the link
//!   reconnect at the shortest backoff forever.

use std::time::Duration;

use crate::time::Mono;

use crate::vocabulary::LinkState;

/// Connects in a row without a reply after which the link reports `no-reply`.
pub const NO_REPLY_AFTER_CONNECTS: u32 = 3;

/// How long a session must have been up (answered, or open for legacy) for the reconnect
/// backoff to start again from its minimum.
pub const HEALTHY_PERIOD: Duration = Duration::from_secs(5);

#[derive(Debug, Clone, Copy)]
struct Session {
    /// When the port was opened (legacy) or the driver first answered (packet).
    up_since: Option<Mono>,
}

/// The supervision state of one link.
#[derive(Debug, Clone)]
pub struct Supervisor {
    read_back: bool,
    address: u8,
    backoff_min: Duration,
    backoff_max: Duration,
    healthy_period: Duration,
    backoff: Duration,
    state: LinkState,
    ever_up: bool,
    silent_connects: u32,
    session: Option<Session>,
}

impl Supervisor {
    /// `read_back`: whether the protocol lets the driver answer (packet protocols).
    pub fn new(
        read_back: bool,
        address: u8,
        backoff_min: Duration,
        backoff_max: Duration,
        healthy_period: Duration,
    ) -> Supervisor {
        Supervisor {
            read_back,
            address,
            backoff_min,
            backoff_max: backoff_max.max(backoff_min),
            healthy_period,
            backoff: backoff_min,
            state: LinkState::Connecting,
            ever_up: false,
            silent_connects: 0,
            session: None,
        }
    }

    /// The state to report now.
    pub fn state(&self) -> LinkState {
        self.state
    }

    /// Connects in a row that ended without a reply.
    pub fn silent_connects(&self) -> u32 {
        self.silent_connects
    }

    /// The port was opened at `now`.
    pub fn on_open(&mut self, now: Mono) -> LinkState {
        if self.read_back {
            self.session = Some(Session { up_since: None });
        } else {
            self.session = Some(Session {
                up_since: Some(now),
            });
            self.ever_up = true;
            self.state = LinkState::UpUnverified;
        }
        self.state
    }

    /// The driver answered at `now` (a reply to a request of ours).
    pub fn on_answer(&mut self, now: Mono) -> LinkState {
        if let Some(session) = &mut self.session
            && session.up_since.is_none()
        {
            session.up_since = Some(now);
            self.ever_up = true;
            self.silent_connects = 0;
            self.state = if self.read_back {
                LinkState::Up
            } else {
                LinkState::UpUnverified
            };
        }
        self.state
    }

    /// The session ended at `now` (line lost, write failed, no reply). Returns the new state
    /// and, when the driver has now been silent for [`NO_REPLY_AFTER_CONNECTS`] connects (said
    /// once, on reaching it), the diagnosis to log.
    pub fn on_session_end(&mut self, now: Mono) -> (LinkState, Option<String>) {
        let Some(session) = self.session.take() else {
            return (self.state, None);
        };
        match session.up_since {
            Some(since) => {
                if now.saturating_duration_since(since) >= self.healthy_period {
                    self.backoff = self.backoff_min;
                }
                self.state = LinkState::Down;
                (self.state, None)
            }
            None => {
                self.silent_connects = self.silent_connects.saturating_add(1);
                if self.silent_connects >= NO_REPLY_AFTER_CONNECTS {
                    let first = self.state != LinkState::NoReply;
                    self.state = LinkState::NoReply;
                    (self.state, first.then(|| self.diagnosis()))
                } else {
                    (self.state, None)
                }
            }
        }
    }

    /// Opening the port failed.
    pub fn on_open_failed(&mut self) -> LinkState {
        self.session = None;
        // A port that does not open is not a silent driver: say what is true now.
        self.state = if self.ever_up || self.state == LinkState::NoReply {
            LinkState::Down
        } else {
            LinkState::Connecting
        };
        self.silent_connects = 0;
        self.state
    }

    /// How long to wait before the next open; doubles the delay for the time after.
    pub fn next_backoff(&mut self) -> Duration {
        let wait = self.backoff;
        self.backoff = (self.backoff * 2).min(self.backoff_max);
        wait
    }

    /// What is likely wrong when the driver does not answer.
    pub fn diagnosis(&self) -> String {
        format!(
            "no reply from address {} after {} connects: check the DIP switches, the baud rate \
             and the wiring",
            self.address, self.silent_connects
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(v: u64) -> Duration {
        Duration::from_millis(v)
    }

    fn packet() -> Supervisor {
        Supervisor::new(true, 129, ms(100), ms(5000), ms(5000))
    }

    #[test]
    fn an_opened_port_is_not_up_until_the_driver_answers() {
        let t0 = Mono::now();
        let mut s = packet();
        assert_eq!(s.on_open(t0), LinkState::Connecting);
        assert_eq!(s.on_answer(t0 + ms(5)), LinkState::Up);
    }

    #[test]
    fn a_silent_driver_never_shows_up_and_is_diagnosed_once() {
        let mut t = Mono::now();
        let mut s = packet();
        let mut states = Vec::new();
        let mut diagnoses = Vec::new();
        for _ in 0..10 {
            states.push(s.on_open(t));
            t += ms(200);
            let (state, diag) = s.on_session_end(t);
            states.push(state);
            diagnoses.extend(diag);
            t += s.next_backoff();
        }
        assert!(!states.contains(&LinkState::Up), "{states:?}");
        assert_eq!(s.state(), LinkState::NoReply);
        assert_eq!(diagnoses.len(), 1, "{diagnoses:?}");
        assert!(diagnoses[0].contains("no reply from address 129"));
        assert!(diagnoses[0].contains("DIP switches, the baud rate and the wiring"));
        // Connecting until the diagnosis, then no-reply: one change, not one per connect.
        let changes = states.windows(2).filter(|w| w[0] != w[1]).count();
        assert_eq!(changes, 1, "{states:?}");
    }

    #[test]
    fn backoff_grows_while_sessions_are_short_and_resets_after_a_healthy_one() {
        let mut t = Mono::now();
        let mut s = packet();
        let mut waits = Vec::new();
        for _ in 0..8 {
            s.on_open(t);
            s.on_answer(t + ms(5));
            t += ms(300); // answered, then lost quickly: not healthy
            s.on_session_end(t);
            let w = s.next_backoff();
            waits.push(w);
            t += w;
        }
        assert_eq!(
            waits,
            vec![
                ms(100),
                ms(200),
                ms(400),
                ms(800),
                ms(1600),
                ms(3200),
                ms(5000),
                ms(5000)
            ]
        );
        s.on_open(t);
        s.on_answer(t + ms(5));
        s.on_session_end(t + ms(5) + HEALTHY_PERIOD);
        assert_eq!(s.next_backoff(), ms(100));
    }

    #[test]
    fn legacy_is_up_unverified_while_the_port_is_open() {
        let t0 = Mono::now();
        let mut s = Supervisor::new(false, 128, ms(100), ms(5000), ms(5000));
        assert_eq!(s.on_open(t0), LinkState::UpUnverified);
        assert_eq!(s.on_session_end(t0 + ms(50)).0, LinkState::Down);
        assert_eq!(s.on_open_failed(), LinkState::Down);
    }

    #[test]
    fn an_answer_after_silence_clears_the_diagnosis() {
        let mut t = Mono::now();
        let mut s = packet();
        for _ in 0..NO_REPLY_AFTER_CONNECTS {
            s.on_open(t);
            t += ms(200);
            s.on_session_end(t);
        }
        assert_eq!(s.state(), LinkState::NoReply);
        s.on_open(t);
        assert_eq!(s.on_answer(t + ms(1)), LinkState::Up);
        assert_eq!(s.silent_connects(), 0);
    }
}
