//! `--gdb HOST:PORT`: a GDB remote stub (the gdbstub crate) in front of a debugged run
//! (`machrt::machine::debug`): every thread processor is a GDB thread, named after its chip,
//! TM and TP; software breakpoints, watchpoints (reads, writes, both), single step and
//! continue; the integer, FP and ray-state registers (`gdb_arch`); memory read and write. The run keeps the board's schedule, so what it computes does not
//! depend on where it was stopped.

use crate::gdb_arch::{Machrt, Regs};
use gdbstub::common::{Signal, Tid};
use gdbstub::conn::{Connection, ConnectionExt};
use gdbstub::stub::{DisconnectReason, GdbStub, MultiThreadStopReason, run_blocking};
use gdbstub::target::ext::base::BaseOps;
use gdbstub::target::ext::base::multithread::{
    MultiThreadBase, MultiThreadResume, MultiThreadResumeOps, MultiThreadSchedulerLocking,
    MultiThreadSchedulerLockingOps, MultiThreadSingleStep, MultiThreadSingleStepOps,
};
use gdbstub::target::ext::breakpoints::{
    Breakpoints, BreakpointsOps, HwWatchpoint, HwWatchpointOps, SwBreakpoint, SwBreakpointOps, WatchKind,
};
use gdbstub::target::ext::thread_extra_info::{ThreadExtraInfo, ThreadExtraInfoOps};
use gdbstub::target::{Target, TargetError, TargetResult};
use machrt::machine::debug::{Debugger, Event, Watchpoint, Why};
use machrt::machine::{Machine, Outcome};
use machrt_core::hart::{HartState, ThreadId};
use std::net::{TcpListener, TcpStream};

/// The debugged run as GDB's target.
pub struct Session<'m> {
    pub machine: &'m mut Machine,
    dbg: Debugger,
    /// The thread GDB asked to step, if any (else every thread continues).
    stepping: Option<ThreadId>,
    /// How the run ended, once it has.
    pub ended: Option<Outcome>,
}

fn tid(t: ThreadId) -> Tid {
    Tid::new(t.0 as usize + 1).expect("thread ids count from 1 in GDB")
}

fn thread(t: Tid) -> ThreadId {
    ThreadId(t.get() as u32 - 1)
}

impl<'m> Session<'m> {
    pub fn new(machine: &'m mut Machine) -> Session<'m> {
        Session { machine, dbg: Debugger::default(), stepping: None, ended: None }
    }

    /// Runs until a thread pauses, the run ends or GDB sends something (checked between
    /// rounds of the schedule).
    fn run(&mut self, mut incoming: impl FnMut() -> bool) -> Result<Option<MultiThreadStopReason<u32>>, String> {
        self.dbg.yield_each_round = true;
        loop {
            let event = self.machine.debug_run(&mut std::io::stdout(), &mut self.dbg)?;
            match event {
                Event::Paused(p) => {
                    self.stepping = None;
                    return Ok(Some(match p.why {
                        Why::Breakpoint => MultiThreadStopReason::SwBreak(tid(p.tid)),
                        Why::Step => MultiThreadStopReason::DoneStep,
                        Why::Watch { addr, write } => MultiThreadStopReason::Watch {
                            tid: tid(p.tid),
                            kind: if write { WatchKind::Write } else { WatchKind::Read },
                            addr,
                        },
                    }));
                }
                Event::Round => {
                    if incoming() {
                        return Ok(None);
                    }
                }
                Event::Ended(o) => {
                    let reason = match &o {
                        Outcome::Exited(code) => MultiThreadStopReason::Exited(*code as u8),
                        Outcome::Tohost(v) => MultiThreadStopReason::Exited((v >> 1) as u8),
                        other => {
                            eprintln!("machrt: the run ended: {}", other.error_text());
                            MultiThreadStopReason::Terminated(Signal::SIGABRT)
                        }
                    };
                    self.ended = Some(o);
                    return Ok(Some(reason));
                }
            }
        }
    }
}

impl Target for Session<'_> {
    type Arch = Machrt;
    type Error = String;

    fn base_ops(&mut self) -> BaseOps<'_, Self::Arch, Self::Error> {
        BaseOps::MultiThread(self)
    }

    fn support_breakpoints(&mut self) -> Option<BreakpointsOps<'_, Self>> {
        Some(self)
    }
}

impl MultiThreadBase for Session<'_> {
    fn read_registers(&mut self, regs: &mut Regs, t: Tid) -> TargetResult<(), Self> {
        let h = self.machine.hart(thread(t)).ok_or(TargetError::NonFatal)?;
        *regs = Regs::of(h);
        Ok(())
    }

    fn write_registers(&mut self, regs: &Regs, t: Tid) -> TargetResult<(), Self> {
        let h = self.machine.hart_mut(thread(t)).ok_or(TargetError::NonFatal)?;
        regs.store(h);
        Ok(())
    }

    fn read_addrs(&mut self, start: u32, data: &mut [u8], _t: Tid) -> TargetResult<usize, Self> {
        let mem = &self.machine.mem;
        for (k, b) in data.iter_mut().enumerate() {
            match mem.load(start.wrapping_add(k as u32), 1) {
                Ok(v) => *b = v as u8,
                Err(_) if k > 0 => return Ok(k),
                Err(_) => return Err(TargetError::NonFatal),
            }
        }
        Ok(data.len())
    }

    fn write_addrs(&mut self, start: u32, data: &[u8], _t: Tid) -> TargetResult<(), Self> {
        let mem = &self.machine.mem;
        if mem.load(start, 1).is_err() || mem.load(start.wrapping_add(data.len().max(1) as u32 - 1), 1).is_err() {
            return Err(TargetError::NonFatal);
        }
        mem.write_bytes(start, data);
        Ok(())
    }

    fn list_active_threads(&mut self, register: &mut dyn FnMut(Tid)) -> Result<(), Self::Error> {
        for h in self.machine.harts() {
            if !matches!(h.state, HartState::Exited(_) | HartState::Parked) {
                register(tid(h.ids.tid));
            }
        }
        Ok(())
    }

    fn support_resume(&mut self) -> Option<MultiThreadResumeOps<'_, Self>> {
        Some(self)
    }

    fn support_thread_extra_info(&mut self) -> Option<ThreadExtraInfoOps<'_, Self>> {
        Some(self)
    }
}

impl MultiThreadResume for Session<'_> {
    fn resume(&mut self) -> Result<(), Self::Error> {
        match self.stepping {
            Some(t) => {
                let instret = self.machine.hart(t).map_or(0, |h| h.instret);
                self.dbg.step(t, instret);
            }
            None => self.dbg.clear_step(),
        }
        Ok(())
    }

    fn clear_resume_actions(&mut self) -> Result<(), Self::Error> {
        self.stepping = None;
        Ok(())
    }

    fn set_resume_action_continue(&mut self, _t: Tid, signal: Option<Signal>) -> Result<(), Self::Error> {
        match signal {
            None => Ok(()),
            Some(s) => Err(format!("machrt threads take no signals (asked to continue with {s})")),
        }
    }

    fn support_single_step(&mut self) -> Option<MultiThreadSingleStepOps<'_, Self>> {
        Some(self)
    }

    fn support_scheduler_locking(&mut self) -> Option<MultiThreadSchedulerLockingOps<'_, Self>> {
        Some(self)
    }
}

impl MultiThreadSchedulerLocking for Session<'_> {
    /// GDB asks that only the stepped thread run; here the other threads run as the board's
    /// schedule has them while the stepped one takes its step (at most a round's worth), so
    /// that stopping changes no result.
    fn set_resume_action_scheduler_lock(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

impl MultiThreadSingleStep for Session<'_> {
    fn set_resume_action_step(&mut self, t: Tid, signal: Option<Signal>) -> Result<(), Self::Error> {
        if let Some(s) = signal {
            return Err(format!("machrt threads take no signals (asked to step with {s})"));
        }
        self.stepping = Some(thread(t));
        Ok(())
    }
}

impl Breakpoints for Session<'_> {
    fn support_sw_breakpoint(&mut self) -> Option<SwBreakpointOps<'_, Self>> {
        Some(self)
    }

    fn support_hw_watchpoint(&mut self) -> Option<HwWatchpointOps<'_, Self>> {
        Some(self)
    }
}

fn watchpoint(addr: u32, len: u32, kind: WatchKind) -> Watchpoint {
    let (read, write) = match kind {
        WatchKind::Write => (false, true),
        WatchKind::Read => (true, false),
        WatchKind::ReadWrite => (true, true),
    };
    Watchpoint { addr, len, read, write }
}

impl HwWatchpoint for Session<'_> {
    fn add_hw_watchpoint(&mut self, addr: u32, len: u32, kind: WatchKind) -> TargetResult<bool, Self> {
        self.dbg.watchpoints.push(watchpoint(addr, len, kind));
        Ok(true)
    }

    fn remove_hw_watchpoint(&mut self, addr: u32, len: u32, kind: WatchKind) -> TargetResult<bool, Self> {
        let w = watchpoint(addr, len, kind);
        let before = self.dbg.watchpoints.len();
        self.dbg.watchpoints.retain(|x| *x != w);
        Ok(self.dbg.watchpoints.len() != before)
    }
}

impl SwBreakpoint for Session<'_> {
    fn add_sw_breakpoint(&mut self, addr: u32, _kind: usize) -> TargetResult<bool, Self> {
        self.dbg.breakpoints.insert(addr);
        Ok(true)
    }

    fn remove_sw_breakpoint(&mut self, addr: u32, _kind: usize) -> TargetResult<bool, Self> {
        Ok(self.dbg.breakpoints.remove(&addr))
    }
}

impl ThreadExtraInfo for Session<'_> {
    fn thread_extra_info(&self, t: Tid, buf: &mut [u8]) -> Result<usize, Self::Error> {
        let Some(h) = self.machine.hart(thread(t)) else { return Ok(0) };
        let text = format!("chip {} TM {} TP {}", h.ids.chip, h.ids.tm, h.ids.tp);
        let n = text.len().min(buf.len());
        buf[..n].copy_from_slice(&text.as_bytes()[..n]);
        Ok(n)
    }
}

struct EventLoop<'m>(std::marker::PhantomData<&'m ()>);

impl<'m> run_blocking::BlockingEventLoop for EventLoop<'m> {
    type Target = Session<'m>;
    type Connection = TcpStream;
    type StopReason = MultiThreadStopReason<u32>;

    #[allow(clippy::type_complexity)]
    fn wait_for_stop_reason(
        target: &mut Session<'m>,
        conn: &mut TcpStream,
    ) -> Result<
        run_blocking::Event<Self::StopReason>,
        run_blocking::WaitForStopReasonError<String, <TcpStream as Connection>::Error>,
    > {
        let stop = target
            .run(|| conn.peek().map(|b| b.is_some()).unwrap_or(true))
            .map_err(run_blocking::WaitForStopReasonError::Target)?;
        match stop {
            Some(reason) => Ok(run_blocking::Event::TargetStopped(reason)),
            None => {
                let byte = conn.read().map_err(run_blocking::WaitForStopReasonError::Connection)?;
                Ok(run_blocking::Event::IncomingData(byte))
            }
        }
    }

    fn on_interrupt(_target: &mut Session<'m>) -> Result<Option<MultiThreadStopReason<u32>>, String> {
        // The run is paused whenever GDB has the floor.
        Ok(Some(MultiThreadStopReason::Signal(Signal::SIGINT)))
    }
}

/// Takes the address GDB will connect to (before the run is built, so that a bad address is
/// reported at once).
pub fn listen(addr: &str) -> Result<TcpListener, String> {
    TcpListener::bind(addr).map_err(|e| format!("error: --gdb {addr}: {e}"))
}

/// Waits for GDB on `listener`, then serves it until it detaches or the run ends; a run GDB
/// detaches from is run to its end, one it kills ends here (an error). Returns how the run
/// ended.
pub fn serve(machine: &mut Machine, listener: &TcpListener) -> Result<Outcome, String> {
    let local = listener.local_addr().map_err(|e| format!("error: --gdb: {e}"))?;
    eprintln!("machrt: waiting for GDB on {local} (target remote {local})");
    let (stream, peer) = listener.accept().map_err(|e| format!("error: --gdb {local}: {e}"))?;
    eprintln!("machrt: GDB connected from {peer}");
    let mut session = Session::new(machine);
    let stub = GdbStub::new(stream);
    match stub.run_blocking::<EventLoop>(&mut session) {
        Ok(DisconnectReason::Disconnect) => eprintln!("machrt: GDB detached; running to the end"),
        Ok(DisconnectReason::Kill) => return Err("error: GDB killed the run".into()),
        Ok(DisconnectReason::TargetExited(_) | DisconnectReason::TargetTerminated(_)) => {}
        // The run is still good: say so and finish it.
        Err(e) => eprintln!("machrt: the GDB connection failed ({e}); running to the end"),
    }
    if let Some(o) = session.ended.clone() {
        return Ok(o);
    }
    let mut dbg = std::mem::take(&mut session.dbg);
    dbg.breakpoints.clear();
    dbg.watchpoints.clear();
    dbg.clear_step();
    dbg.yield_each_round = false;
    loop {
        match session.machine.debug_run(&mut std::io::stdout(), &mut dbg)? {
            Event::Ended(o) => return Ok(o),
            Event::Paused(_) | Event::Round => {}
        }
    }
}
