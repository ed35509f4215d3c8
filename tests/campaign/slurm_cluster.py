"""A private one-node Slurm cluster for tests (docs/CAMPAIGN.md, ../shared/ENVIRONMENT.md):
munged, slurmctld and slurmd from Debian's munge and slurm-wlm, as root, in a scratch
directory with their own key, socket, ports, state and logs, so they disturb nothing else.

    with OneNodeCluster() as c:          # c.env: SLURM_CONF for sbatch/squeue/scancel
        subprocess.run(["sbatch", ...], env=c.env)

Cleanup on every exit path: jobs cancelled and waited for, then the daemons stopped (SIGTERM,
then SIGKILL) by the pids this object started, job step daemons of this cluster (found by the
SLURM_CONF in their environment) killed. When the test is killed outright: the daemons run in
the foreground as its children with PR_SET_PDEATHSIG = SIGKILL, so they die with it, and a
detached slurm_reaper.py kills the job steps they leave and removes the scratch directory.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

DAEMONS = ("/usr/sbin/munged", "/usr/sbin/slurmctld", "/usr/sbin/slurmd")
CLIENTS = ("sbatch", "squeue", "scancel", "sinfo")
PR_SET_PDEATHSIG = 1


class ClusterError(RuntimeError):
    pass


def missing() -> list[str]:
    out = [d for d in DAEMONS if not os.access(d, os.X_OK)]
    out += [c for c in CLIENTS if shutil.which(c) is None]
    return out


def _die_with_parent():
    libc = ctypes.CDLL("libc.so.6", use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    os.setpgid(0, 0)  # own process group: a terminal's ^C reaches the test, not them


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class OneNodeCluster:
    def __init__(self, cpus: int | None = None, keep: bool = False):
        self.cpus = cpus or os.cpu_count() or 1
        self.keep = keep
        self.dir = ""
        self.procs: dict[str, subprocess.Popen] = {}
        self.env: dict[str, str] = {}
        self.node = socket.gethostname().split(".")[0]

    # --- start ---------------------------------------------------------------------------
    def __enter__(self) -> "OneNodeCluster":
        if os.geteuid() != 0:
            raise ClusterError("the one-node cluster runs its daemons as root")
        if missing():
            raise ClusterError("not installed: " + ", ".join(missing()) + " (bash tools/setup.sh)")
        self.dir = tempfile.mkdtemp(prefix="swarm-slurm-")
        os.chmod(self.dir, 0o755)  # munged wants its socket's directory searchable
        try:
            self._start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def path(self, name: str) -> str:
        return os.path.join(self.dir, name)

    def _spawn(self, name: str, cmd: list[str]) -> None:
        log = open(self.path(f"{name}.out"), "wb")
        self.procs[name] = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                            stdin=subprocess.DEVNULL, env=self.env,
                                            preexec_fn=_die_with_parent, cwd=self.dir)
        log.close()

    def _start_reaper(self) -> None:
        """slurm_reaper.py, detached (double fork, new session, no inherited descriptors), so
        that a test killed outright still leaves no job step behind."""
        reaper = os.path.join(os.path.dirname(os.path.abspath(__file__)), "slurm_reaper.py")
        with open(f"/proc/{os.getpid()}/stat") as f:
            ticks = f.read().rsplit(")", 1)[1].split()[19]
        argv = [sys.executable, reaper, str(os.getpid()), ticks, self.dir]
        pid = os.fork()
        if pid == 0:  # child: a new session, then the grandchild execs the reaper
            try:
                os.setsid()
                if os.fork() > 0:
                    os._exit(0)
                null = os.open(os.devnull, os.O_RDWR)
                for fd in (0, 1, 2):
                    os.dup2(null, fd)
                os.closerange(3, 65536)
                os.execv(argv[0], argv)
            finally:
                os._exit(127)
        os.waitpid(pid, 0)

    def _start(self) -> None:
        self._start_reaper()
        key = self.path("munge.key")
        with open(key, "wb") as f:
            f.write(os.urandom(128))
        os.chmod(key, 0o600)
        sock = self.path("munge.socket")
        for d in ("state", "spool"):
            os.makedirs(self.path(d))
        ctld_port, d_port = _free_port(), _free_port()
        conf = self.path("slurm.conf")
        with open(conf, "w") as f:
            f.write("\n".join([
                f"ClusterName=swarmtest{os.getpid()}",
                f"SlurmctldHost={self.node}",
                f"SlurmctldPort={ctld_port}",
                f"SlurmdPort={d_port}",
                "SlurmUser=root", "SlurmdUser=root",
                "AuthType=auth/munge", f"AuthInfo=socket={sock}", "CredType=cred/munge",
                f"StateSaveLocation={self.path('state')}",
                f"SlurmdSpoolDir={self.path('spool')}",
                f"SlurmctldPidFile={self.path('slurmctld.pid')}",
                f"SlurmdPidFile={self.path('slurmd.pid')}",
                f"SlurmctldLogFile={self.path('slurmctld.log')}",
                f"SlurmdLogFile={self.path('slurmd.log')}",
                "ProctrackType=proctrack/linuxproc", "TaskPlugin=task/none",
                "SelectType=select/cons_tres", "SelectTypeParameters=CR_Core",
                "ReturnToService=2", "MpiDefault=none", "JobCompType=jobcomp/none",
                "AccountingStorageType=accounting_storage/none",
                "SchedulerType=sched/backfill", "MinJobAge=60",
                f"NodeName={self.node} CPUs={self.cpus} State=UNKNOWN",
                f"PartitionName=debug Nodes={self.node} Default=YES MaxTime=INFINITE State=UP",
            ]) + "\n")
        self.env = dict(os.environ, SLURM_CONF=conf)
        self._spawn("munged", ["/usr/sbin/munged", "--foreground", "--force",
                               f"--socket={sock}", f"--key-file={key}",
                               f"--pid-file={self.path('munged.pid')}",
                               f"--seed-file={self.path('munged.seed')}",
                               f"--log-file={self.path('munged.log')}"])
        self._wait(lambda: os.path.exists(sock), 10, "munged did not create its socket")
        self._spawn("slurmctld", ["/usr/sbin/slurmctld", "-D", "-f", conf])
        self._spawn("slurmd", ["/usr/sbin/slurmd", "-D", "-f", conf, "-N", self.node])
        self._wait(self._idle, 60, "the node did not come up idle")

    def _idle(self) -> bool:
        for name, p in self.procs.items():
            if p.poll() is not None:
                raise ClusterError(f"{name} exited ({p.returncode}):\n{self.logs()}")
        r = subprocess.run(["sinfo", "-h", "-o", "%T"], capture_output=True, text=True,
                           env=self.env, timeout=30)
        return r.returncode == 0 and r.stdout.strip() == "idle"

    def _wait(self, cond, timeout: float, what: str) -> None:
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if cond():
                return
            time.sleep(0.2)
        raise ClusterError(f"{what} within {timeout:g} s:\n{self.logs()}")

    def logs(self) -> str:
        out = []
        for name in ("munged.out", "munged.log", "slurmctld.log", "slurmd.log",
                     "slurmctld.out", "slurmd.out"):
            try:
                with open(self.path(name), errors="replace") as f:
                    tail = f.read()[-2000:]
                out.append(f"--- {name}\n{tail}")
            except OSError:
                pass
        return "\n".join(out)

    # --- stop ------------------------------------------------------------------------------
    def _steps(self) -> list[int]:
        """slurmstepd processes of this cluster (their environment names our slurm.conf)."""
        conf = f"SLURM_CONF={self.path('slurm.conf')}".encode()
        out = []
        for pid in filter(str.isdigit, os.listdir("/proc")):
            try:
                with open(f"/proc/{pid}/cmdline", "rb") as f:
                    if not f.read().startswith(b"slurmstepd"):
                        continue
                with open(f"/proc/{pid}/environ", "rb") as f:
                    if conf in f.read().split(b"\0"):
                        out.append(int(pid))
            except OSError:
                pass
        return out

    def stop(self) -> None:
        if self.env and "slurmctld" in self.procs and self.procs["slurmctld"].poll() is None:
            try:
                subprocess.run(["scancel", "--full", "--user=root"], env=self.env,
                               capture_output=True, timeout=30)
                t0 = time.monotonic()
                while time.monotonic() - t0 < 20:
                    q = subprocess.run(["squeue", "-h"], env=self.env, capture_output=True,
                                       text=True, timeout=30)
                    if q.returncode != 0 or not q.stdout.strip():
                        break
                    time.sleep(0.3)
            except (OSError, subprocess.SubprocessError):
                pass
        for name in ("slurmd", "slurmctld", "munged"):
            p = self.procs.get(name)
            if p is None or p.poll() is not None:
                continue
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=15)
        for pid in self._steps():
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        if self.dir and not self.keep:
            shutil.rmtree(self.dir, ignore_errors=True)

    def running(self) -> list[str]:
        return [n for n, p in self.procs.items() if p.poll() is None]
