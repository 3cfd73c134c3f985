//! The NGC core: one struct stepped with measurements and `dt`, taking operator commands.
//!
//! Per step: encoders -> IMU checks and heading filter -> speed estimate, dead reckoning and
//! position fixes -> faults and reactions -> guidance (by mode) -> heading control and fin
//! scheduling -> tail frequency -> motor speed loops -> duties and telemetry. No clock, no
//! I/O, and no allocation in [`Core::step`] (the heading-filter buffer is sized in
//! [`Core::new`]; a mission's waypoints are allocated by [`Core::command`] at upload).
//!
//! Frames: world x, y in metres; heading counter-clockwise from +x (z up), rad.

use super::config::{ConfigError, EndOfMission, NgcConfig, Reaction};
use super::encoder::Encoder;
use super::failsafe::{self, Monitors, Observations, Reactions};
use super::fin_scheduler::{FinCommand, FinScheduler, Stroke, Tracking};
use super::guidance::{LosGuidance, TurnLead};
use super::heading_control::{scheduled, turn_demand, turn_rate};
use super::imu_plausibility::{ImuChecks, ImuPlausibility};
pub use super::interface::{BODY_LENGTH_M, Command, CoreInput, CoreOutput, Rejection, Telemetry};
use super::mission::{Waypoint, check_mission};
use super::navigation::{HeadingFilter, ImuStatus, SpeedEstimator, check_imu, window_for_tail_hz};
use super::position_fix::PositionFilter;
use super::reference::HeadingReference;
use super::sideslip::Sideslip;
use super::speed_loop::SpeedLoop;
use super::table::wrap_pi;
use super::tail::{max_speed_m_s, tail_hz_for_speed};
use crate::vocabulary::{Fault, FaultSet, FinDirection, Mode, RejectReason};

/// The navigation, guidance and control core.
#[derive(Debug, Clone)]
pub struct Core {
    cfg: NgcConfig,
    mode: Mode,
    filter: HeadingFilter,
    speed: SpeedEstimator,
    position: PositionFilter,
    sideslip: Sideslip,
    fin_enc: Encoder,
    tail_enc: Encoder,
    fin_loop: SpeedLoop,
    tail_loop: SpeedLoop,
    fin: FinScheduler,
    monitors: Monitors,
    /// The loop-overrun fault is held until this time, s.
    overrun_until_s: f64,
    heading_sp_rad: f64,
    /// The setpoint's own rate, rad/s: the shaped reference's in a mission, 0 for a held heading.
    heading_sp_rate_rad_s: f64,
    /// A mission's shaped heading reference (the setpoint follows it).
    reference: HeadingReference,
    /// Take the heading setpoint from the first estimate (HeadingHold before any IMU sample).
    hold_pending: bool,
    speed_sp_m_s: f64,
    manual_fin_hz: f64,
    manual_tail_hz: f64,
    mission: Vec<Waypoint>,
    los: LosGuidance,
    mission_complete: bool,
    cross_track_m: f64,
    reactions: Reactions,
    imu_checks: ImuPlausibility,
    out: CoreOutput,
}

impl Core {
    /// Validate the configuration and build a core in mode Idle.
    pub fn new(cfg: &NgcConfig) -> Result<Core, ConfigError> {
        cfg.validate()?;
        Ok(Core {
            filter: HeadingFilter::from_config(&cfg.navigation, cfg.rates.imu_max_hz),
            fin_enc: Encoder::new(&cfg.encoders.fin),
            tail_enc: Encoder::new(&cfg.encoders.tail),
            cfg: cfg.clone(),
            mode: Mode::Idle,
            speed: SpeedEstimator::default(),
            position: PositionFilter::new(&cfg.navigation.position_fix),
            sideslip: Sideslip::default(),
            fin_loop: SpeedLoop::new(),
            tail_loop: SpeedLoop::new(),
            fin: FinScheduler::new(),
            monitors: Monitors::default(),
            overrun_until_s: f64::NEG_INFINITY,
            heading_sp_rad: 0.0,
            heading_sp_rate_rad_s: 0.0,
            reference: HeadingReference::default(),
            hold_pending: true,
            speed_sp_m_s: 0.0,
            manual_fin_hz: 0.0,
            manual_tail_hz: 0.0,
            mission: Vec::new(),
            los: LosGuidance::default(),
            mission_complete: false,
            cross_track_m: 0.0,
            reactions: Reactions::default(),
            imu_checks: ImuPlausibility::new(
                &cfg.heading_control.manoeuvring_map,
                cfg.tail.max_hz,
                cfg.rates.imu_max_hz,
            ),
            out: CoreOutput::default(),
        })
    }

    /// The IMU feed as the shell sees it (publishers attached, samples received since start),
    /// at `now_s`; checked against one source at `rates.imu_max_hz`. A harness without a bus
    /// need not call it.
    pub fn observe_imu_feed(&mut self, now_s: f64, publishers: usize, samples_received: u64) {
        self.imu_checks
            .observe_feed(now_s, publishers, samples_received);
    }

    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Puts the position estimate at `(x_m, y_m)`, m, with its initial σ (the shell's known
    /// start pose: the simulated vehicle's `[start]`). Not finite or beyond
    /// `guidance.max_abs_coord_m` is rejected and nothing changes.
    pub fn set_position(&mut self, x_m: f64, y_m: f64) -> Result<(), Rejection> {
        if !(x_m.is_finite() && y_m.is_finite()) {
            return Err(Rejection::new(
                RejectReason::NotFinite,
                format!("position ({x_m}, {y_m})"),
            ));
        }
        let limit = self.cfg.guidance.max_abs_coord_m;
        if x_m.abs() > limit || y_m.abs() > limit {
            return Err(Rejection::new(
                RejectReason::OutOfRange,
                format!("position ({x_m}, {y_m}) m, allowed |x|, |y| <= {limit}"),
            ));
        }
        self.position.set_position(x_m, y_m);
        Ok(())
    }

    pub fn config(&self) -> &NgcConfig {
        &self.cfg
    }

    /// Output of the last step.
    pub fn last_output(&self) -> CoreOutput {
        self.out
    }

    fn heading_faults_active(&self) -> bool {
        self.reactions.enter_failsafe_heading_modes
    }

    /// Reject leaving Idle/Failsafe for a moving mode while a failsafe cause is active.
    fn check_can_move(&self, heading_mode: bool) -> Result<(), Rejection> {
        if self.reactions.enter_failsafe {
            return Err(Rejection::new(
                RejectReason::FaultActive,
                format!(
                    "active faults forbid moving: {}",
                    self.out
                        .telemetry
                        .faults
                        .iter()
                        .map(|f| f.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        }
        if heading_mode && self.heading_faults_active() {
            return Err(Rejection::new(
                RejectReason::FaultActive,
                "IMU stale or invalid: no heading to control",
            ));
        }
        Ok(())
    }

    fn enter_heading_hold(&mut self, heading_rad: Option<f64>) {
        if self.mode != Mode::HeadingHold {
            self.fin.force_release();
        }
        self.mode = Mode::HeadingHold;
        match heading_rad {
            Some(h) => {
                self.heading_sp_rad = wrap_pi(h);
                self.hold_pending = false;
            }
            None => {
                self.hold_pending = !self.filter.initialised();
                self.heading_sp_rad = self.filter.heading_rad();
            }
        }
    }

    fn clear_latched(&mut self) {
        self.fin_enc.clear_frozen();
        self.tail_enc.clear_frozen();
    }

    /// Apply an operator command. NaN, infinities and out-of-range values are rejected and
    /// nothing changes.
    pub fn command(&mut self, cmd: Command) -> Result<(), Rejection> {
        match cmd {
            Command::Stop => {
                self.mode = Mode::Idle;
                self.speed_sp_m_s = 0.0;
                self.manual_fin_hz = 0.0;
                self.manual_tail_hz = 0.0;
                self.fin.force_release();
                self.clear_latched();
                Ok(())
            }
            Command::SetMode(m) => {
                match m {
                    Mode::Idle | Mode::Failsafe => {
                        self.fin.force_release();
                        self.mode = m;
                    }
                    Mode::HeadingHold => {
                        self.check_can_move(true)?;
                        self.enter_heading_hold(None);
                    }
                    Mode::Mission => {
                        self.check_can_move(true)?;
                        if self.mission.is_empty() {
                            return Err(Rejection::new(
                                RejectReason::BadMission,
                                "no mission uploaded",
                            ));
                        }
                        self.start_mission();
                    }
                    Mode::Manual => {
                        self.check_can_move(false)?;
                        self.fin.force_release();
                        self.mode = Mode::Manual;
                        self.manual_fin_hz = 0.0;
                        self.manual_tail_hz = 0.0;
                    }
                }
                self.clear_latched();
                Ok(())
            }
            Command::SetHeading { heading_rad } => {
                if !heading_rad.is_finite() {
                    return Err(Rejection::new(
                        RejectReason::NotFinite,
                        format!("heading_rad = {heading_rad}"),
                    ));
                }
                if heading_rad.abs() > 100.0 {
                    return Err(Rejection::new(
                        RejectReason::OutOfRange,
                        format!("heading_rad = {heading_rad}, allowed [-100, 100]"),
                    ));
                }
                if matches!(self.mode, Mode::Manual | Mode::Failsafe) {
                    return Err(Rejection::new(
                        RejectReason::WrongMode,
                        format!("set-heading not allowed in {}", self.mode.name()),
                    ));
                }
                self.check_can_move(true)?;
                self.enter_heading_hold(Some(heading_rad));
                Ok(())
            }
            Command::SetSpeed { speed_bl_s } => {
                if !speed_bl_s.is_finite() {
                    return Err(Rejection::new(
                        RejectReason::NotFinite,
                        format!("speed_bl_s = {speed_bl_s}"),
                    ));
                }
                let max_bl_s = max_speed_m_s(&self.cfg.tail) / BODY_LENGTH_M;
                if !(0.0..=max_bl_s).contains(&speed_bl_s) {
                    return Err(Rejection::new(
                        RejectReason::OutOfRange,
                        format!("speed_bl_s = {speed_bl_s}, allowed [0, {max_bl_s}]"),
                    ));
                }
                self.speed_sp_m_s = speed_bl_s * BODY_LENGTH_M;
                Ok(())
            }
            Command::UploadMission { waypoints } => {
                check_mission(&self.cfg.guidance, &waypoints)
                    .map_err(|(reason, msg)| Rejection::new(reason, msg))?;
                self.mission = waypoints;
                self.mission_complete = false;
                if self.mode == Mode::Mission {
                    self.start_mission();
                }
                Ok(())
            }
            Command::Manual {
                fin_hz_signed,
                tail_hz,
            } => {
                if !fin_hz_signed.is_finite() || !tail_hz.is_finite() {
                    return Err(Rejection::new(
                        RejectReason::NotFinite,
                        format!("fin_hz_signed = {fin_hz_signed}, tail_hz = {tail_hz}"),
                    ));
                }
                let fd = &self.cfg.fin_drive;
                let f = fin_hz_signed.abs();
                if f != 0.0 && !(fd.min_hz..=fd.max_hz).contains(&f) {
                    return Err(Rejection::new(
                        RejectReason::OutOfRange,
                        format!(
                            "|fin_hz_signed| = {f}, allowed 0 or [{}, {}]",
                            fd.min_hz, fd.max_hz
                        ),
                    ));
                }
                if !(0.0..=self.cfg.tail.max_hz).contains(&tail_hz) {
                    return Err(Rejection::new(
                        RejectReason::OutOfRange,
                        format!("tail_hz = {tail_hz}, allowed [0, {}]", self.cfg.tail.max_hz),
                    ));
                }
                if self.mode == Mode::Failsafe {
                    return Err(Rejection::new(
                        RejectReason::WrongMode,
                        "manual drive not allowed in failsafe: stop or change mode first",
                    ));
                }
                self.check_can_move(false)?;
                if self.mode != Mode::Manual {
                    self.fin.force_release();
                }
                self.mode = Mode::Manual;
                self.manual_fin_hz = fin_hz_signed;
                self.manual_tail_hz = tail_hz;
                Ok(())
            }
        }
    }

    fn start_mission(&mut self) {
        self.fin.force_release();
        self.mode = Mode::Mission;
        self.los = LosGuidance::start(self.position.x_m(), self.position.y_m());
        self.reference =
            HeadingReference::at(self.filter.heading_rad(), self.filter.yaw_rate_rad_s());
        self.mission_complete = false;
    }

    /// One control step, `dt_s` seconds after the previous one (the time that really
    /// elapsed). A `dt_s` that is not a positive finite number changes nothing and repeats the
    /// last output. A `dt_s` longer than `rates.max_step_s` is a loop overrun: the encoders
    /// still measure over the whole `dt_s` (a stall's count change over the stall's length,
    /// so the speed keeps its sign), the fault is raised for `failsafe.loop_overrun_hold_s`
    /// with its configured reaction, the speed loops restart from the measured speeds, and
    /// everything else integrates `rates.max_step_s`.
    ///
    /// The stages run in this order, each a function of its own: `read_encoders`,
    /// `navigate`, `monitor_faults`, `guide`,
    /// `schedule_fin_drive`, `tail_target_hz`, `run_speed_loops`,
    /// `telemetry`.
    pub fn step(&mut self, input: &CoreInput, dt_s: f64) -> CoreOutput {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return self.out;
        }
        let overran = dt_s > self.cfg.rates.max_step_s;
        let dt = dt_s.min(self.cfg.rates.max_step_s);
        if overran {
            self.overrun_until_s = input.now_s + self.cfg.failsafe.loop_overrun_hold_s;
        }
        // The encoders measure over the time that really elapsed.
        let motors = self.read_encoders(input, dt_s);
        let nav = self.navigate(input, &motors, dt);
        let (faults, reactions) = self.monitor_faults(input, &nav);
        if overran {
            // The demand the loops held before the stall is stale: start again from where the
            // motors are, never from an integral or a slewed setpoint of another time.
            self.fin_loop.reset(motors.fin_hz);
            self.tail_loop.reset(motors.tail_hz);
        }
        self.guide(&nav, dt);
        let err = wrap_pi(self.heading_sp_rad - nav.heading_rad);
        let fin_cmd = self.schedule_fin_drive(err, &nav, dt);
        let tail_target_hz = self.tail_target_hz();
        let drive = self.run_speed_loops(input, &reactions, fin_cmd, tail_target_hz, &motors, dt);
        self.out = CoreOutput {
            fin_duty: drive.fin_duty,
            tail_duty: drive.tail_duty,
            telemetry: Telemetry {
                loop_overrun_s: if overran { dt_s } else { 0.0 },
                ..self.telemetry(input, &nav, err, &motors, &drive, faults)
            },
        };
        self.out
    }

    /// Encoders: the duty applied since the last step (none while the link is down), and the
    /// measured motor speeds.
    fn read_encoders(&mut self, input: &CoreInput, elapsed_s: f64) -> MotorSpeeds {
        let (applied_fin, applied_tail) = if input.link_up {
            (self.out.fin_duty, self.out.tail_duty)
        } else {
            (0.0, 0.0)
        };
        self.fin_enc
            .update(input.fin_encoder, applied_fin, elapsed_s);
        self.tail_enc
            .update(input.tail_encoder, applied_tail, elapsed_s);
        let fin_hz = if self.fin_enc.valid() {
            self.fin_enc.speed_hz()
        } else {
            0.0
        };
        let tail_hz = if self.tail_enc.valid() {
            self.tail_enc.speed_hz()
        } else {
            0.0
        };
        let tail_hz_for_nav = if self.tail_enc.valid() {
            tail_hz
        } else {
            self.out.telemetry.tail_hz_commanded
        };
        MotorSpeeds {
            fin_hz,
            tail_hz,
            tail_hz_for_nav,
        }
    }

    /// Navigation: IMU checks, heading filter, speed estimate, dead reckoning and the newest
    /// position fix.
    fn navigate(&mut self, input: &CoreInput, motors: &MotorSpeeds, dt: f64) -> Navigation {
        let cfg = &self.cfg;
        let imu = check_imu(&cfg.navigation, input.imu.as_ref(), input.now_s);
        let plausibility = match input.imu {
            Some(m) if !imu.stale && !imu.invalid => self.imu_checks.check_sample(&m),
            _ => {
                self.imu_checks.reset_sample_history();
                self.imu_checks.checks()
            }
        };
        match input.imu {
            Some(m) if !imu.stale && !imu.invalid && !plausibility.any() => {
                let window = window_for_tail_hz(&cfg.navigation, motors.tail_hz_for_nav);
                self.filter.push(&m, window, motors.tail_hz_for_nav);
            }
            _ => self.filter.reset(),
        }
        let heading_rad = self.filter.heading_rad();
        let yaw_rate_rad_s = self.filter.yaw_rate_rad_s();
        let speed_m_s = self.speed.update(
            &cfg.navigation,
            &cfg.heading_control.manoeuvring_map,
            motors.tail_hz_for_nav,
            motors.fin_hz,
            dt,
        );
        let pf = &cfg.navigation.position_fix;
        self.position.predict(pf, heading_rad, speed_m_s, dt);
        let (dx, dy) =
            self.sideslip
                .step(&cfg.sideslip, heading_rad, speed_m_s, yaw_rate_rad_s, dt);
        self.position.displace(dx, dy);
        if let Some(fix) = &input.position_fix {
            self.position
                .update(pf, fix, input.now_s, heading_rad, speed_m_s);
        }
        Navigation {
            imu,
            plausibility,
            heading_rad,
            yaw_rate_rad_s,
            speed_m_s,
        }
    }

    /// Faults and reactions: a moving mode that a fault forbids falls to Failsafe.
    fn monitor_faults(&mut self, input: &CoreInput, nav: &Navigation) -> (FaultSet, Reactions) {
        let obs = Observations {
            imu_stale: nav.imu.stale,
            imu_invalid: nav.imu.invalid,
            link_down: !input.link_up,
            fin_frozen: self.fin_enc.frozen(),
            tail_frozen: self.tail_enc.frozen(),
            fin_read_error: self.fin_enc.read_error(),
            tail_read_error: self.tail_enc.read_error(),
            battery_v: input.battery_v,
            loop_overrun: input.now_s < self.overrun_until_s,
            driver_temperature_c: input.driver_temperature_c,
        };
        let (mut faults, mut reactions) =
            failsafe::evaluate(&self.cfg.failsafe, &mut self.monitors, &obs);
        // Implausible IMU data is treated as an invalid IMU (same configured reaction).
        let plausibility = nav.plausibility;
        faults.set(
            Fault::ImuYawRateImplausible,
            plausibility.yaw_rate_implausible,
        );
        faults.set(
            Fault::ImuHeadingInconsistent,
            plausibility.heading_inconsistent,
        );
        faults.set(Fault::ImuExtraPublisher, plausibility.extra_publisher);
        faults.set(Fault::ImuSampleRate, plausibility.sample_rate_too_high);
        if self.cfg.failsafe.imu == Reaction::Failsafe && plausibility.any() {
            reactions.enter_failsafe_heading_modes = true;
        }
        self.reactions = reactions;
        let heading_mode = matches!(self.mode, Mode::HeadingHold | Mode::Mission);
        let moving = heading_mode || self.mode == Mode::Manual;
        if moving
            && (reactions.enter_failsafe
                || (heading_mode && reactions.enter_failsafe_heading_modes))
        {
            self.mode = Mode::Failsafe;
            self.fin.force_release();
        }
        (faults, reactions)
    }

    /// Guidance: the heading setpoint by mode. In a mission, line of sight turning onto the
    /// next leg early by the wheel-over distance of the turn it plans, the setpoint the shaped
    /// reference that turns at the planned rate ([`Self::planned_turn`]).
    fn guide(&mut self, nav: &Navigation, dt: f64) {
        let heading_rad = nav.heading_rad;
        let (turn_rate_rad_s, accel_rad_s2) = self.planned_turn(nav.speed_m_s);
        let cfg = &self.cfg;
        self.cross_track_m = 0.0;
        self.heading_sp_rate_rad_s = 0.0;
        match self.mode {
            Mode::Idle | Mode::Failsafe | Mode::Manual => {
                self.heading_sp_rad = heading_rad;
            }
            Mode::HeadingHold => {
                if self.hold_pending && self.filter.initialised() {
                    self.heading_sp_rad = heading_rad;
                    self.hold_pending = false;
                }
            }
            Mode::Mission => {
                let speed = nav.speed_m_s.max(0.0);
                let lead_s = scheduled(&cfg.heading_control, nav.speed_m_s).brake_lead_s;
                let lead = TurnLead {
                    radius_m: speed / turn_rate_rad_s,
                    build_up_m: speed * (0.5 * turn_rate_rad_s / accel_rad_s2 + lead_s),
                };
                match self.los.step(
                    &cfg.guidance,
                    &self.mission,
                    self.position.x_m(),
                    self.position.y_m(),
                    lead,
                ) {
                    Some(o) => {
                        self.reference
                            .step(o.heading_rad, turn_rate_rad_s, accel_rad_s2, dt);
                        self.heading_sp_rad = self.reference.heading_rad();
                        self.heading_sp_rate_rad_s = self.reference.rate_rad_s();
                        self.cross_track_m = o.cross_track_m;
                    }
                    None => {
                        self.mission_complete = true;
                        match cfg.guidance.end_of_mission {
                            EndOfMission::Idle => {
                                self.mode = Mode::Idle;
                                self.speed_sp_m_s = 0.0;
                                self.fin.force_release();
                            }
                            EndOfMission::HoldHeading => {
                                self.mode = Mode::HeadingHold;
                                self.heading_sp_rad = wrap_pi(self.los.last_leg_rad());
                                self.hold_pending = false;
                            }
                        }
                    }
                }
            }
        }
    }

    /// The turn a mission plans at `speed_m_s`: `guidance.turn_rate_fraction` of the
    /// manoeuvring map's top rate there (rad/s, > 0), and the planned braking deceleration
    /// (rad/s², > 0).
    fn planned_turn(&self, speed_m_s: f64) -> (f64, f64) {
        let hc = &self.cfg.heading_control;
        let top = turn_rate(&hc.manoeuvring_map, self.cfg.fin_drive.max_hz, speed_m_s);
        (
            (self.cfg.guidance.turn_rate_fraction * top).max(1e-3),
            scheduled(hc, speed_m_s).brake_decel_rad_s2,
        )
    }

    /// Heading control and fin scheduling: the turn demand for heading error `err` (rad),
    /// engaged or parked by the scheduler; manual drive as commanded.
    fn schedule_fin_drive(&mut self, err: f64, nav: &Navigation, dt: f64) -> FinCommand {
        let cfg = &self.cfg;
        let crank = self.fin_enc.valid().then(|| self.fin_enc.crank_rad());
        match self.mode {
            Mode::HeadingHold | Mode::Mission => {
                let (rate, speed) = (nav.yaw_rate_rad_s, nav.speed_m_s);
                let sp_rate = self.heading_sp_rate_rad_s;
                let d = turn_demand(
                    &cfg.heading_control,
                    cfg.fin_drive.max_hz,
                    err,
                    rate,
                    speed,
                    sp_rate,
                );
                let tracking = Tracking {
                    err_rad: err,
                    rate_rad_s: rate,
                    setpoint_rate_rad_s: sp_rate,
                };
                // The angle one power stroke at the parking frequency turns the body.
                let f = cfg.fin_drive.park_max_hz;
                let stroke = Stroke {
                    crank_rad: crank,
                    turn_rad: turn_rate(&cfg.heading_control.manoeuvring_map, f, speed) / f,
                };
                match self.fin.schedule(
                    &cfg.heading_control,
                    &cfg.fin_drive,
                    tracking,
                    stroke,
                    d.fin_hz_signed,
                    dt,
                ) {
                    Some(hz) => FinCommand::Run { hz_signed: hz },
                    None => self.fin.park(&cfg.fin_drive, crank, err, stroke.turn_rad),
                }
            }
            Mode::Manual if self.manual_fin_hz != 0.0 => FinCommand::Run {
                hz_signed: self.manual_fin_hz,
            },
            _ => {
                self.fin.force_release();
                self.fin.park(&cfg.fin_drive, crank, 0.0, 0.0)
            }
        }
    }

    /// Tail drive: the tail-beat frequency target, Hz.
    fn tail_target_hz(&self) -> f64 {
        match self.mode {
            Mode::HeadingHold | Mode::Mission => {
                tail_hz_for_speed(&self.cfg.tail, self.speed_sp_m_s)
            }
            Mode::Manual => self.manual_tail_hz,
            Mode::Idle | Mode::Failsafe => 0.0,
        }
    }

    /// Speed loops: duties that drive each motor to its target, zero where the link, a fault
    /// or an invalid encoder forbids driving.
    fn run_speed_loops(
        &mut self,
        input: &CoreInput,
        reactions: &Reactions,
        fin_cmd: FinCommand,
        tail_target_hz: f64,
        motors: &MotorSpeeds,
        dt: f64,
    ) -> Drive {
        let cfg = &self.cfg;
        let fin_ok = input.link_up && !reactions.stop_fin && self.fin_enc.valid();
        let (fin_hz_cmd, fin_duty) = match fin_cmd {
            FinCommand::Run { hz_signed } if fin_ok => (
                hz_signed,
                self.fin_loop
                    .step(&cfg.speed_loops.fin, hz_signed, motors.fin_hz, dt),
            ),
            FinCommand::Run { hz_signed } => {
                self.fin_loop.reset(0.0);
                (hz_signed, 0.0)
            }
            FinCommand::Hold => {
                self.fin_loop.reset(motors.fin_hz);
                (0.0, 0.0)
            }
        };
        let tail_ok = input.link_up
            && !reactions.stop_tail
            && self.tail_enc.valid()
            && self.mode != Mode::Failsafe;
        let tail_duty =
            if !tail_ok || (tail_target_hz == 0.0 && self.tail_loop.setpoint_hz() == 0.0) {
                self.tail_loop.reset(0.0);
                0.0
            } else {
                self.tail_loop
                    .step(&cfg.speed_loops.tail, tail_target_hz, motors.tail_hz, dt)
            };
        Drive {
            fin_hz_cmd,
            fin_duty,
            tail_target_hz,
            tail_duty,
        }
    }

    /// Telemetry: what this step estimated, commanded and measured.
    fn telemetry(
        &self,
        input: &CoreInput,
        nav: &Navigation,
        err: f64,
        motors: &MotorSpeeds,
        drive: &Drive,
        faults: FaultSet,
    ) -> Telemetry {
        let fin_engaged = match self.mode {
            Mode::Manual => self.manual_fin_hz != 0.0,
            _ => self.fin.engaged(),
        };
        let fin_direction = if !fin_engaged {
            FinDirection::Parked
        } else if drive.fin_hz_cmd >= 0.0 {
            FinDirection::Port
        } else {
            FinDirection::Starboard
        };
        Telemetry {
            stamp_s: input.now_s,
            mode: self.mode,
            heading_est_rad: nav.heading_rad,
            yaw_rate_est_rad_s: nav.yaw_rate_rad_s,
            speed_est_m_s: nav.speed_m_s,
            x_m: self.position.x_m(),
            y_m: self.position.y_m(),
            position_sigma_x_m: self.position.sigma_x_m(),
            position_sigma_y_m: self.position.sigma_y_m(),
            speed_scale: self.position.speed_scale(),
            position_fixes_accepted: self.position.accepted(),
            position_fixes_rejected: self.position.rejected(),
            heading_setpoint_rad: self.heading_sp_rad,
            heading_error_rad: err,
            speed_setpoint_m_s: self.speed_sp_m_s,
            fin_direction,
            fin_engaged,
            fin_parked: self.fin.parked() && !fin_engaged,
            fin_engagements: self.fin.engagements(),
            fin_hz_commanded: drive.fin_hz_cmd,
            fin_hz_measured: motors.fin_hz,
            fin_crank_rad: self.fin_enc.crank_rad(),
            tail_hz_commanded: drive.tail_target_hz,
            tail_hz_measured: motors.tail_hz,
            fin_duty: drive.fin_duty,
            tail_duty: drive.tail_duty,
            faults,
            waypoint_index: self.los.index.min(u32::MAX as usize) as u32,
            waypoints_total: self.mission.len().min(u32::MAX as usize) as u32,
            mission_complete: self.mission_complete,
            cross_track_m: self.cross_track_m,
            loop_overrun_s: 0.0,
            imu_sequence_used: input.imu.map_or(0, |m| m.sequence),
            imu_stamp_used_s: input.imu.map_or(f64::NAN, |m| m.stamp_s),
        }
    }
}

/// Measured motor speeds of one step.
#[derive(Debug, Clone, Copy)]
struct MotorSpeeds {
    /// Fin crank rate from its encoder, Hz (0 while the encoder is invalid).
    fin_hz: f64,
    /// Tail crank rate from its encoder, Hz (0 while the encoder is invalid).
    tail_hz: f64,
    /// Tail-beat frequency navigation uses, Hz: measured, or the last commanded while the
    /// tail encoder is invalid.
    tail_hz_for_nav: f64,
}

/// What navigation estimated in one step.
#[derive(Debug, Clone, Copy)]
struct Navigation {
    imu: ImuStatus,
    plausibility: ImuChecks,
    heading_rad: f64,
    yaw_rate_rad_s: f64,
    speed_m_s: f64,
}

/// What the speed loops commanded in one step.
#[derive(Debug, Clone, Copy)]
struct Drive {
    /// Fin-drive frequency commanded, Hz, signed (+ = port).
    fin_hz_cmd: f64,
    fin_duty: f64,
    /// Tail-beat frequency target, Hz.
    tail_target_hz: f64,
    tail_duty: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ngc::EncoderReading;

    fn core() -> Core {
        let cfg = NgcConfig::from_daemon_toml_str(include_str!("../../../configs/ngc.toml"))
            .unwrap_or_else(|e| panic!("{e}"));
        Core::new(&cfg).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn set_position_moves_the_dead_reckoning_and_refuses_bad_values() {
        let mut c = core();
        c.set_position(10.0, -2.5).unwrap();
        let input = CoreInput {
            now_s: 1.0,
            imu: None,
            position_fix: None,
            fin_encoder: EncoderReading::Count(0),
            tail_encoder: EncoderReading::Count(0),
            link_up: true,
            battery_v: None,
            driver_temperature_c: None,
        };
        let out = c.step(&input, 0.01);
        assert_eq!((out.telemetry.x_m, out.telemetry.y_m), (10.0, -2.5));
        for (x, y, reason) in [
            (f64::NAN, 0.0, RejectReason::NotFinite),
            (0.0, f64::INFINITY, RejectReason::NotFinite),
            (1e9, 0.0, RejectReason::OutOfRange),
        ] {
            let e = c.set_position(x, y).unwrap_err();
            assert_eq!(e.reason, reason, "{x}, {y}: {}", e.message);
        }
        let out = c.step(&input, 0.01);
        assert_eq!((out.telemetry.x_m, out.telemetry.y_m), (10.0, -2.5));
    }
}
