"""A one-node Slurm cluster on this machine, to try the Slurm path of sweeps (and to test it).

Debian's ``slurmctld``, ``slurmd``, ``munge`` and ``slurm-client`` packages
(``apt-get install slurmctld slurmd munge slurm-client``), started by root without systemd, with
everything in one folder (but munged's socket): the munge key, ``slurm.conf`` (one node of this
machine's CPUs, one partition ``local``, ports picked free), the daemons' state, spool, pid and
log files. Nothing under ``/etc`` or ``/run`` is used, so it runs beside any other Slurm or munge
of the machine::

    python3 -m couette_dem.studies.slurm_local start /tmp/slurm   # prints export SLURM_CONF=...
    export SLURM_CONF=/tmp/slurm/slurm.conf
    couette-dem sweep SWEEP.toml --out DIR --slurm
    python3 -m couette_dem.studies.slurm_local stop /tmp/slurm

:func:`unavailable` says why it cannot start here (not root, a package missing), :func:`start`
starts it and waits until ``srun hostname`` answers, :func:`stop` cancels its jobs and stops its
daemons by their pid files.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from couette_dem.common.errors import CouetteError

#: the programs a local cluster needs, and the Debian package of each
PROGRAMS = {
    "munged": "munge",
    "mungekey": "munge",
    "slurmctld": "slurmctld",
    "slurmd": "slurmd",
    "sbatch": "slurm-client",
    "srun": "slurm-client",
    "sinfo": "slurm-client",
    "squeue": "slurm-client",
    "scancel": "slurm-client",
}
#: the daemons, in the order they start (and stop in reverse)
DAEMONS = ("munged", "slurmctld", "slurmd")
#: the cluster's folders and their modes: munged wants its socket's folder open to all, its key's to root
FOLDER_MODES = {"": 0o755, "munge": 0o700, "run": 0o755, "state": 0o700, "spool": 0o700, "log": 0o755}
#: the partition of the local cluster
PARTITION = "local"
#: seconds a killed job's processes get between SIGTERM and SIGKILL (Slurm's KillWait)
KILL_WAIT_S = 5

CONF_TEMPLATE = """\
# a one-node Slurm cluster written by couette_dem.studies.slurm_local
ClusterName=couette
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={d_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket={socket}
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
KillWait={kill_wait}
SlurmctldPidFile={folder}/run/slurmctld.pid
SlurmdPidFile={folder}/run/slurmd.pid
StateSaveLocation={folder}/state
SlurmdSpoolDir={folder}/spool
SlurmctldLogFile={folder}/log/slurmctld.log
SlurmdLogFile={folder}/log/slurmd.log
NodeName={host} NodeAddr=127.0.0.1 NodeHostname={host} CPUs={cpus} RealMemory={memory_mb} State=UNKNOWN
PartitionName={partition} Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""


class SlurmStartError(CouetteError):
    """The local Slurm cluster did not start; the message says which daemon and where its log is."""


@dataclass(frozen=True)
class LocalSlurm:
    """A local cluster's folder and the settings it was written with.

    Attributes
    ----------
    folder : Path
        Everything of the cluster: ``slurm.conf``, ``munge/``, ``run/`` (socket, pid files),
        ``state/``, ``spool/``, ``log/``.
    cpus : int
        CPUs of its one node, -.
    memory_mb : int
        Memory of its one node, MB (below the machine's, as Slurm requires).
    socket : Path
        The munge daemon's socket, in a folder of its own under the system's temporary folder:
        munged wants every folder above its socket open to all, which a private ``folder`` may
        not be.
    """

    folder: Path
    cpus: int
    memory_mb: int
    socket: Path

    @property
    def conf(self) -> Path:
        """Its ``slurm.conf``: clients find the cluster through ``SLURM_CONF`` set to this path."""
        return self.folder / "slurm.conf"

    def environment(self) -> dict[str, str]:
        """This process's environment with ``SLURM_CONF`` pointing at the cluster."""
        return {**os.environ, "SLURM_CONF": str(self.conf)}

    def pid(self, daemon: str) -> int | None:
        """The process id of one of :data:`DAEMONS`, None when it has none (or never started)."""
        path = self.folder / "run" / f"{daemon}.pid"
        try:
            return int(path.read_text().split()[0])
        except (OSError, ValueError, IndexError):
            return None


def unavailable() -> str | None:
    """Why a local cluster cannot start here (None when it can)."""
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        return "a local Slurm cluster needs root (its daemons run as root, without systemd)"
    missing = sorted({pkg for prog, pkg in PROGRAMS.items() if shutil.which(prog) is None})
    if missing:
        return f"Slurm is not installed: apt-get install {' '.join(missing)}"
    return None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _memory_mb() -> int:
    """90 % of this machine's memory, MB (Slurm refuses a node that has less than it says)."""
    for line in Path("/proc/meminfo").read_text().splitlines():
        if line.startswith("MemTotal:"):
            return int(int(line.split()[1]) / 1024 * 0.9)
    return 1024


def write(folder: str | Path, cpus: int | None = None) -> LocalSlurm:
    """Write the cluster's folder: the munge key and ``slurm.conf`` (nothing is started)."""
    folder = Path(folder).resolve()
    if (folder / "slurm.conf").exists():
        raise SlurmStartError(f"{folder} holds a slurm.conf already: stop that cluster and remove it, or give another")
    socket_folder = Path(tempfile.mkdtemp(prefix="couette-munge-"))
    socket_folder.chmod(0o755)
    slurm = LocalSlurm(folder, cpus or os.cpu_count() or 1, _memory_mb(), socket_folder / "munge.socket")
    for sub, mode in FOLDER_MODES.items():
        (folder / sub).mkdir(parents=True, exist_ok=True)
        (folder / sub).chmod(mode)
    subprocess.run(["mungekey", "--create", f"--keyfile={folder}/munge/munge.key"], check=True, capture_output=True)
    host = socket.gethostname().split(".")[0]
    slurm.conf.write_text(
        CONF_TEMPLATE.format(
            host=host,
            folder=folder,
            socket=slurm.socket,
            ctld_port=_free_port(),
            d_port=_free_port(),
            cpus=slurm.cpus,
            memory_mb=slurm.memory_mb,
            partition=PARTITION,
            kill_wait=KILL_WAIT_S,
        )
    )
    return slurm


def _daemon_argv(slurm: LocalSlurm, daemon: str) -> list[str]:
    f = slurm.folder
    if daemon == "munged":
        return [
            "munged",
            f"--socket={slurm.socket}",
            f"--key-file={f}/munge/munge.key",
            f"--log-file={f}/log/munged.log",
            f"--pid-file={f}/run/munged.pid",
            f"--seed-file={f}/munge/munged.seed",
        ]
    return [daemon, "-f", str(slurm.conf)]


def _answers(slurm: LocalSlurm, timeout: float) -> str | None:
    """None once ``sinfo`` shows the node up and ``srun hostname`` runs, else what was last seen."""
    env = slurm.environment()
    deadline = time.monotonic() + timeout
    seen = "no answer"
    while time.monotonic() < deadline:
        info = subprocess.run(["sinfo", "-h", "-o", "%T"], env=env, capture_output=True, text=True)
        seen = (info.stdout + info.stderr).strip() or "no node"
        if info.returncode == 0 and info.stdout.strip().rstrip("*") in ("idle", "mixed", "allocated"):
            left = max(5.0, deadline - time.monotonic())
            try:
                run = subprocess.run(["srun", "hostname"], env=env, capture_output=True, text=True, timeout=left)
            except subprocess.TimeoutExpired:
                return "srun hostname did not answer"
            if run.returncode == 0:
                return None
            seen = run.stderr.strip()
        time.sleep(0.5)
    return seen


def start(folder: str | Path, *, cpus: int | None = None, timeout: float = 60.0) -> LocalSlurm:
    """Write the cluster in ``folder`` (a new or empty folder), start its daemons and wait until a
    job runs; stops what it started and raises :class:`SlurmStartError` if it does not."""
    reason = unavailable()
    if reason:
        raise SlurmStartError(reason)
    slurm = write(folder, cpus)
    try:
        for daemon in DAEMONS:
            done = subprocess.run(_daemon_argv(slurm, daemon), capture_output=True, text=True, env=slurm.environment())
            if done.returncode != 0:
                raise SlurmStartError(
                    f"{daemon} did not start ({done.stderr.strip() or done.returncode}); see {slurm.folder}/log"
                )
        problem = _answers(slurm, timeout)
        if problem:
            raise SlurmStartError(f"the local cluster did not run a job in {timeout:g} s: {problem}; see {folder}/log")
    except BaseException:
        stop(slurm)
        raise
    return slurm


def open_folder(folder: str | Path) -> LocalSlurm:
    """The cluster written earlier in ``folder`` (to stop it)."""
    folder = Path(folder).resolve()
    text = (folder / "slurm.conf").read_text() if (folder / "slurm.conf").is_file() else ""
    node = next((line for line in text.splitlines() if line.startswith("NodeName=")), "")
    fields = dict(part.split("=", 1) for part in node.split())
    auth = next((line for line in text.splitlines() if line.startswith("AuthInfo=socket=")), "")
    if not fields or not auth:
        raise SlurmStartError(f"{folder} holds no slurm.conf of a local cluster")
    return LocalSlurm(folder, int(fields["CPUs"]), int(fields["RealMemory"]), Path(auth.split("=", 2)[2]))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _runs(pid: int, daemon: str) -> bool:
    """Whether process ``pid`` is alive and is ``daemon`` (a pid file can outlive its process,
    and its number be given to another)."""
    try:
        return _alive(pid) and Path(f"/proc/{pid}/comm").read_text().strip() == daemon
    except OSError:
        return False


def stop(slurm: LocalSlurm, timeout: float = 15.0) -> None:
    """Cancel the cluster's jobs, then stop its daemons (SIGTERM, SIGKILL after ``timeout`` s)."""
    env = slurm.environment()
    if slurm.pid("slurmctld") is not None:
        jobs = subprocess.run(["squeue", "-h", "-o", "%i"], env=env, capture_output=True, text=True, timeout=30)
        ids = jobs.stdout.split()
        if ids:
            subprocess.run(["scancel", *ids], env=env, capture_output=True, timeout=30)
            deadline = time.monotonic() + KILL_WAIT_S + timeout
            while time.monotonic() < deadline:
                left = subprocess.run(["squeue", "-h", "-o", "%i"], env=env, capture_output=True, text=True)
                if left.returncode != 0 or not left.stdout.split():
                    break
                time.sleep(0.5)
    pids = [pid for daemon in reversed(DAEMONS) if (pid := slurm.pid(daemon)) is not None and _runs(pid, daemon)]
    for pid in pids:
        os.kill(pid, signal.SIGTERM)
    deadline = time.monotonic() + timeout
    while any(_alive(pid) for pid in pids) and time.monotonic() < deadline:
        time.sleep(0.2)
    for pid in pids:
        if _alive(pid):
            os.kill(pid, signal.SIGKILL)
    if slurm.socket.parent.name.startswith("couette-munge-"):
        shutil.rmtree(slurm.socket.parent, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    """``python3 -m couette_dem.studies.slurm_local start|stop FOLDER``."""
    p = argparse.ArgumentParser(description="a one-node Slurm cluster on this machine, all in FOLDER")
    p.add_argument("action", choices=("start", "stop"))
    p.add_argument("folder")
    p.add_argument("--cpus", type=int, default=None, help="CPUs of the node (default: all of this machine's)")
    args = p.parse_args(argv)
    try:
        if args.action == "start":
            slurm = start(args.folder, cpus=args.cpus)
            print(f"export SLURM_CONF={slurm.conf}")
        else:
            stop(open_folder(args.folder))
    except CouetteError as err:
        print(f"error: {err}")
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
