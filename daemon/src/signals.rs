//! Installing a flag-setting signal handler: the one `sigaction` call the shells share, and the
//! stop flag every shell polls (scomberctl, scomber-ahrs, the gateway and shore tools; the plant
//! adds its cable flag). The handler must only store atomics (async-signal-safe).

/// Installs `handler` for each of `signals`, with `SA_RESTART` and no `SA_SIGINFO`.
pub fn install_handler(
    signals: &[libc::c_int],
    handler: extern "C" fn(libc::c_int),
) -> std::io::Result<()> {
    for &signal in signals {
        // SAFETY: a zeroed sigaction with a plain handler (an `extern "C" fn(c_int)`, as
        // SA_SIGINFO is not set); the callers' handlers only store atomics.
        let rc = unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = handler as libc::sighandler_t;
            action.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

/// Set by [`install_stop_handler`]'s handler when SIGTERM or SIGINT arrives.
pub static STOP_REQUESTED: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

extern "C" fn on_stop_signal(_signal: libc::c_int) {
    STOP_REQUESTED.store(true, std::sync::atomic::Ordering::Release);
}

/// Installs the stop handler of every shell: SIGTERM and SIGINT set [`STOP_REQUESTED`].
pub fn install_stop_handler() -> std::io::Result<()> {
    install_handler(&[libc::SIGTERM, libc::SIGINT], on_stop_signal)
}

/// `true` once SIGTERM or SIGINT arrived (after [`install_stop_handler`]).
pub fn stop_requested() -> bool {
    STOP_REQUESTED.load(std::sync::atomic::Ordering::Acquire)
}
