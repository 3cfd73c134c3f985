//! scomberd's top level: start the link and the control thread, tell systemd when ready, ping
//! the watchdog while the loop is healthy, and on SIGTERM/SIGINT stop the motors and exit.
//!
//! Every way out ends with the link's shutdown, which writes and flushes stop commands for both
//! channels; if even that fails, the driver's serial timeout (set on every connect) stops them.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use iceoryx2::service::ipc;
use tokio::signal::unix::{SignalKind, signal};

use crate::sabertooth::link::LinkHandle;
use crate::service::config::DaemonConfig;
use crate::service::control_thread::{self, Shared};
use crate::service::notify::Notifier;
use crate::service::rt_alloc;
use crate::time::monotonic_ns;

/// How the daemon ended (the process exit code follows from it).
#[derive(Debug, PartialEq, Eq)]
pub enum Exit {
    /// A signal asked it to stop and it stopped cleanly: exit 0.
    Stopped,
    /// Something failed; the motors were commanded to stop: exit 1 (systemd restarts it).
    Failed(String),
}

/// Runs the daemon until a signal or a failure. Must be called inside a tokio runtime.
pub async fn run(cfg: DaemonConfig) -> Exit {
    let notifier = Notifier::from_env();
    let link = match LinkHandle::spawn(cfg.link.clone()) {
        Ok(link) => link,
        Err(e) => return Exit::Failed(format!("cannot start the serial link: {e}")),
    };
    let shared = Arc::new(Shared::default());
    let (ready_tx, ready_rx) = tokio::sync::oneshot::channel::<()>();
    let thread = {
        let cfg = cfg.clone();
        let duties = link.duty_sender();
        let status = link.status();
        let shared = shared.clone();
        std::thread::Builder::new()
            .name("scomber-control".into())
            .spawn(move || {
                control_thread::run::<ipc::Service>(&cfg, duties, status, shared, move || {
                    let _ = ready_tx.send(());
                    // From the first tick on (the bus and the core are set up), the thread's
                    // small allocations (iceoryx2's per-sample state) come from the pool.
                    rt_alloc::serve_this_thread();
                })
            })
    };
    let thread = match thread {
        Ok(t) => t,
        Err(e) => {
            return finish(
                link,
                Exit::Failed(format!("cannot start the control thread: {e}")),
            )
            .await;
        }
    };

    let (mut sigterm, mut sigint) = match (
        signal(SignalKind::terminate()),
        signal(SignalKind::interrupt()),
    ) {
        (Ok(t), Ok(i)) => (t, i),
        _ => {
            shared.shutdown.store(true, Ordering::Release);
            let _ = tokio::task::spawn_blocking(move || thread.join()).await;
            return finish(link, Exit::Failed("cannot install signal handlers".into())).await;
        }
    };

    let mut thread_done = tokio::task::spawn_blocking(move || thread.join());
    let period = Duration::from_secs_f64(1.0 / cfg.ngc.rates.control_hz);
    tokio::select! {
        r = ready_rx => {
            if r.is_err() {
                // The thread ended before it was ready: its error is in the join result.
                let exit = thread_exit(thread_done.await);
                return finish(link, exit).await;
            }
        }
        r = &mut thread_done => return finish(link, thread_exit(r)).await,
    }
    tracing::info!(
        config_prefix = %cfg.bus.prefix,
        control_hz = cfg.ngc.rates.control_hz,
        state_hz = cfg.bus.state_rate_hz,
        "scomberd running"
    );
    notifier.ready("control loop running");

    // Ping at half WatchdogSec, only while ticks are fresh (a stuck loop lets systemd restart us).
    let ping_every = notifier
        .watchdog_ping_interval()
        .unwrap_or(Duration::from_millis(500));
    let mut watchdog =
        tokio::time::interval_at(tokio::time::Instant::now() + ping_every, ping_every);
    let stale_after_ns = (5 * period.as_nanos()) as u64;
    // Housekeeping off the control thread: every 10 s, reclaim the shared memory and ports of
    // processes that died (a monitor killed mid-read), so their slots are free again. Not more
    // often: it lists every iceoryx2 node on the machine (12 % of the daemon's CPU at once a
    // second in the benchmark), and a process that creates a node cleans the dead ones itself
    // (iceoryx2's `cleanup_dead_nodes_on_creation`), so a new monitor does not wait for this.
    let mut housekeeping = tokio::time::interval(Duration::from_secs(10));
    let mut fallbacks_seen = 0;
    let exit = loop {
        tokio::select! {
            _ = sigterm.recv() => break None,
            _ = sigint.recv() => break None,
            r = &mut thread_done => break Some(thread_exit(r)),
            _ = housekeeping.tick() => {
                let cleaned = tokio::task::spawn_blocking(crate::bus::node::cleanup_stale_resources::<ipc::Service>).await;
                match cleaned {
                    Ok(Ok(report)) if report.cleaned > 0 => tracing::info!(?report, "reclaimed resources of dead processes"),
                    Ok(Err(e)) => tracing::warn!("dead-process cleanup failed: {e}"),
                    _ => {}
                }
                // The control thread's system-allocator calls: none in steady state; iceoryx2
                // connecting a new subscriber on a publish makes some (tests/bus_alloc.rs).
                let pool = rt_alloc::stats();
                if pool.fallbacks > fallbacks_seen {
                    tracing::info!(
                        fallbacks = pool.fallbacks,
                        pool_allocs = pool.pool_allocs,
                        "control thread used the system allocator (a subscriber attaching does)"
                    );
                    fallbacks_seen = pool.fallbacks;
                }
            }
            _ = watchdog.tick() => {
                let last = shared.last_tick_ns.load(Ordering::Acquire);
                if last != 0 && monotonic_ns().saturating_sub(last) < stale_after_ns {
                    notifier.watchdog();
                } else {
                    tracing::warn!("control loop late: withholding the watchdog ping");
                }
            }
        }
    };
    let exit = match exit {
        Some(failed) => failed,
        None => {
            // Before the thread tears its bus down (which allocates, served or not).
            let pool = rt_alloc::stats();
            tracing::info!(
                pool_allocs = pool.pool_allocs,
                fallbacks = pool.fallbacks,
                "control thread allocation pool"
            );
            tracing::info!("signal received: stopping the motors");
            notifier.stopping();
            shared.shutdown.store(true, Ordering::Release);
            match tokio::time::timeout(Duration::from_millis(500), thread_done).await {
                Ok(r) => match thread_exit(r) {
                    Exit::Failed(m) => Exit::Failed(m),
                    Exit::Stopped => Exit::Stopped,
                },
                Err(_) => Exit::Failed("control thread did not stop within 500 ms".into()),
            }
        }
    };
    finish(link, exit).await
}

type JoinResult =
    Result<std::thread::Result<Result<(), control_thread::ControlError>>, tokio::task::JoinError>;

fn thread_exit(r: JoinResult) -> Exit {
    match r {
        Ok(Ok(Ok(()))) => Exit::Stopped,
        Ok(Ok(Err(e))) => Exit::Failed(format!("control thread failed: {e}")),
        Ok(Err(_)) | Err(_) => Exit::Failed("control thread panicked".into()),
    }
}

/// Stops the motors through the link (written and flushed), then reports.
async fn finish(link: LinkHandle, exit: Exit) -> Exit {
    match tokio::time::timeout(Duration::from_millis(400), link.shutdown()).await {
        Ok(Ok(())) => tracing::info!("motors stopped, link closed"),
        Ok(Err(e)) => tracing::error!(
            "stop not confirmed on the line ({e}); the driver's serial timeout will stop the motors"
        ),
        Err(_) => tracing::error!(
            "link shutdown timed out; the driver's serial timeout will stop the motors"
        ),
    }
    if let Exit::Failed(m) = &exit {
        tracing::error!("{m}");
    }
    exit
}
