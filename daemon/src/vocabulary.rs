//! Shared vocabulary of the control core and the vehicle bus: operating modes, fault flags,
//! command-rejection reasons, fin-drive direction and link state.
//!
//! These are plain `#[repr(u32)]` enums (declared with the crate's `wire_enum!` macro) so that
//! bus messages can carry them as `u32` and every process (daemon, plant, scomberctl, third-party
//! tools) decodes them the same way.

wire_enum! {
    /// Operating mode of the vehicle.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
    pub enum Mode: u32, decode from_u32 {
        /// Motors stopped, fins parked feathered.
        #[default]
        Idle = 0 => "idle",
        /// Hold a commanded heading at a commanded speed.
        HeadingHold = 1 => "heading-hold",
        /// Follow an uploaded list of waypoints with line-of-sight guidance.
        Mission = 2 => "mission",
        /// Operator sets fin-drive frequency/direction and tail frequency directly.
        Manual = 3 => "manual",
        /// A failsafe stopped the vehicle; leaves only by an operator command.
        Failsafe = 4 => "failsafe",
    }
}

wire_enum! {
    /// One fault condition. Each is a bit in a [`FaultSet`]; its wire value is that bit's mask.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
    pub enum Fault: u32, decode from_mask {
        /// No IMU sample newer than the configured staleness.
        ImuStale = 1 << 0 => "imu-stale",
        /// The IMU flagged its sample invalid, or a value was NaN/infinite/out of range.
        ImuInvalid = 1 << 1 => "imu-invalid",
        /// The serial link to the motor driver is down.
        LinkDown = 1 << 2 => "link-down",
        /// Fin motor driven but its encoder count did not change.
        FinEncoderFrozen = 1 << 3 => "fin-encoder-frozen",
        /// Tail motor driven but its encoder count did not change.
        TailEncoderFrozen = 1 << 4 => "tail-encoder-frozen",
        /// The fin encoder could not be read.
        FinEncoderRead = 1 << 5 => "fin-encoder-read",
        /// The tail encoder could not be read.
        TailEncoderRead = 1 << 6 => "tail-encoder-read",
        /// Battery voltage read back from the driver is below the configured threshold.
        BatteryLow = 1 << 7 => "battery-low",
        /// The control loop missed its deadline.
        LoopOverrun = 1 << 8 => "loop-overrun",
        /// Driver temperature above the configured limit.
        DriverOverTemperature = 1 << 9 => "driver-over-temperature",
        /// The IMU reports a yaw rate beyond what the vehicle can turn (the manoeuvring map's
        /// top turn rate with a margin).
        ImuYawRateImplausible = 1 << 10 => "imu-yaw-rate-implausible",
        /// The IMU's heading does not follow its own integrated gyro (jumps, flips, a frozen
        /// heading while the gyro turns).
        ImuHeadingInconsistent = 1 << 11 => "imu-heading-inconsistent",
        /// More than one publisher on the IMU service: two sources would be interleaved.
        ImuExtraPublisher = 1 << 12 => "imu-extra-publisher",
        /// More IMU samples per second than the configured IMU rate allows.
        ImuSampleRate = 1 << 13 => "imu-sample-rate",
    }
}

/// A set of [`Fault`]s as a bit mask (`u32` on the bus).
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct FaultSet(pub u32);

impl FaultSet {
    pub const EMPTY: FaultSet = FaultSet(0);

    pub fn contains(self, fault: Fault) -> bool {
        self.0 & fault as u32 != 0
    }
    pub fn insert(&mut self, fault: Fault) {
        self.0 |= fault as u32;
    }
    pub fn remove(&mut self, fault: Fault) {
        self.0 &= !(fault as u32);
    }
    pub fn set(&mut self, fault: Fault, active: bool) {
        if active {
            self.insert(fault)
        } else {
            self.remove(fault)
        }
    }
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
    /// The faults in this set, in [`Fault::ALL`] order.
    pub fn iter(self) -> impl Iterator<Item = Fault> {
        Fault::ALL.into_iter().filter(move |f| self.contains(*f))
    }
    /// Faults present in `self` but not in `before`.
    pub fn raised_since(self, before: FaultSet) -> FaultSet {
        FaultSet(self.0 & !before.0)
    }
}

wire_enum! {
    /// Why a command was rejected.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
    pub enum RejectReason: u32, decode from_u32 {
        /// A value was NaN or infinite.
        NotFinite = 1 => "not-finite",
        /// A value was outside its allowed range.
        OutOfRange = 2 => "out-of-range",
        /// The command is not allowed in the current mode.
        WrongMode = 3 => "wrong-mode",
        /// A mission had no waypoints or too many.
        BadMission = 4 => "bad-mission",
        /// An active fault forbids it (e.g. leaving failsafe while the IMU is stale).
        FaultActive = 5 => "fault-active",
        /// Unknown command kind or malformed request.
        Malformed = 6 => "malformed",
    }
}

wire_enum! {
    /// Direction the fin-drive motor spins. Positive turns the vehicle to port (counter-clockwise
    /// seen from above, positive yaw rate about a z-up axis); the reversed beat is the mirrored
    /// stroke and turns it to starboard.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
    pub enum FinDirection: i32, decode from_i32 {
        /// Fin drive disengaged, fins parked feathered.
        #[default]
        Parked = 0,
        /// Motor forward: yaw moment positive (turn to port / counter-clockwise, z up).
        Port = 1,
        /// Motor reversed: yaw moment negative (turn to starboard / clockwise, z up).
        Starboard = -1,
    }
}

wire_enum! {
    /// State of the serial link to the motor driver.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
    pub enum LinkState: u32, decode from_u32 {
        /// The driver has not answered yet since start (port not open, or open and silent).
        #[default]
        Connecting = 0 => "connecting",
        /// The driver answered on this connection (packet protocols: a Get reply).
        Up = 1 => "up",
        /// The line was up and is lost; reconnecting.
        Down = 2 => "down",
        /// Stopped at shutdown.
        ShutDown = 3 => "shut-down",
        /// Legacy protocol, port open and commands written: it has no read-back, so whether a
        /// driver hears them cannot be known.
        UpUnverified = 4 => "up-unverified",
        /// The port opens but the driver has not answered several connects in a row (wrong
        /// address, baud rate or wiring).
        NoReply = 5 => "no-reply",
    }
}

impl LinkState {
    /// Whether commands are reaching the driver as far as the link can tell (answered, or
    /// legacy with the port open).
    pub fn is_up(self) -> bool {
        matches!(self, LinkState::Up | LinkState::UpUnverified)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fault_bits_are_distinct_and_round_trip() {
        let mut set = FaultSet::EMPTY;
        for f in Fault::ALL {
            assert!(!set.contains(f));
            set.insert(f);
            assert!(set.contains(f));
        }
        assert_eq!(set.iter().count(), Fault::ALL.len());
        set.remove(Fault::LinkDown);
        assert!(!set.contains(Fault::LinkDown));
        assert_eq!(
            FaultSet(Fault::ImuStale as u32 | Fault::LinkDown as u32).raised_since(set),
            FaultSet(Fault::LinkDown as u32)
        );
    }

    #[test]
    fn modes_round_trip_through_u32() {
        for m in Mode::ALL {
            assert_eq!(Mode::from_u32(m as u32), Some(m));
        }
        assert_eq!(Mode::from_u32(99), None);
    }
}
