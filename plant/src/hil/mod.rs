//! Hardware-in-the-loop emulation: the physics in real time behind the hardware interfaces the
//! daemon uses on the vehicle (serial port, counter files, IMU samples on the bus).

pub mod pty;
