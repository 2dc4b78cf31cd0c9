"""Evaluating the modes concurrently (seed 001, Section V-A: "parallel computing with MPI").

:class:`SerialEvaluator` calls planner.evaluate_mode for each mode in turn; :class:`ProcessEvaluator`
keeps a persistent worker process for every mode but the first (multiprocessing, fork-free
"spawn" context so it also works from a threaded rclpy process), each holding its own
PlannerContext, sends every cycle's PlannerInput to all of them at once over pipes and evaluates
the first mode itself meanwhile: the modes really run at the same time on different cores. Both return the same ModeResults for the same input (pure function, same code,
same config): tested bit for bit.

Why not the project's executor (nao_gait_nodes.executor): it fans out independent jobs and starts
them per call; a 20 ms cycle needs workers that stay up with their context loaded.
"""
from __future__ import annotations

import multiprocessing as mp
from typing import Dict, Optional, Sequence

from .planner import ModeResult, PlannerContext, PlannerInput, evaluate_mode


class SerialEvaluator:
    def __init__(self, modes: Sequence[str], config: Optional[dict] = None):
        self.modes = list(modes)
        self.ctx = PlannerContext.build(config)

    def evaluate(self, inp: PlannerInput, flags: Optional[dict] = None) -> Dict[str, ModeResult]:
        flags = flags or {}
        return {m: evaluate_mode(inp, m, self.ctx, **flags) for m in self.modes}

    def close(self) -> None:
        pass


def _worker(conn, mode: str, config: Optional[dict]) -> None:
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)     # Ctrl-C stops the parent, which ends us
    ctx = PlannerContext.build(config)
    conn.send("ready")
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):                  # the parent went away
            break
        if msg is None:
            break
        inp, flags = msg
        try:
            conn.send(("ok", evaluate_mode(inp, mode, ctx, **flags)))
        except Exception as e:  # noqa: BLE001 - the error goes back to the caller, named
            conn.send(("error", f"{type(e).__name__}: {e}"))
    conn.close()


class ProcessEvaluator:
    """One persistent worker process per mode but the first, which the calling process evaluates
    itself meanwhile (it would only wait otherwise): n modes on n processes."""

    def __init__(self, modes: Sequence[str], config: Optional[dict] = None, start_timeout_s: float = 60.0):
        self.modes = list(modes)
        self.local_mode = self.modes[0]
        self.ctx = PlannerContext.build(config)
        ctx = mp.get_context("spawn")
        self._conns, self._procs = {}, {}
        for m in self.modes[1:]:
            a, b = ctx.Pipe()
            p = ctx.Process(target=_worker, args=(b, m, config), daemon=True, name=f"mode_planner_{m}")
            p.start()
            self._conns[m], self._procs[m] = a, p
        for m, c in self._conns.items():
            if not c.poll(start_timeout_s):
                self.close()
                raise RuntimeError(f"mode planner worker {m!r} did not start within {start_timeout_s} s")
            c.recv()

    def evaluate(self, inp: PlannerInput, flags: Optional[dict] = None) -> Dict[str, ModeResult]:
        msg = (inp, dict(flags or {}))
        for m in self._conns:
            self._conns[m].send(msg)
        out = {self.local_mode: evaluate_mode(inp, self.local_mode, self.ctx, **dict(flags or {}))}
        for m in self._conns:
            status, res = self._conns[m].recv()
            if status != "ok":
                raise RuntimeError(f"mode {m}: {res}")
            out[m] = res
        return {m: out[m] for m in self.modes}

    def close(self) -> None:
        for m, c in list(self._conns.items()):
            try:
                c.send(None)
            except (OSError, BrokenPipeError):
                pass
        for p in self._procs.values():
            p.join(timeout=5)
            if p.is_alive():
                p.terminate()
                p.join(timeout=2)
        self._conns, self._procs = {}, {}

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001
            pass


def make_evaluator(modes: Sequence[str], config: Optional[dict] = None, parallel: bool = True):
    return ProcessEvaluator(modes, config) if parallel else SerialEvaluator(modes, config)
