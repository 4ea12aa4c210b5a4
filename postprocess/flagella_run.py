"""Runs flagella and reads what a run writes: status.json, its .pvd collections, its grid.

flagella writes OUTPUT_DIR/status.json: {"status": "running", ...} at the start and, at the
end, {"status": "finished" | "stopped", "reason": the stop message ("" when finished),
"step": int, "time": s, "checkpoint": file name in OUTPUT_DIR of the checkpoint of the last
stable state, or null, "steps_taken", "wall_time" (s), "mean_dt" (s), "output_dir"}. A run
that stopped itself (unstable, or a step failed) exits with 2, one that finished with 0; one
stopped by SIGTERM or SIGINT says "stopped" (reason "interrupted by SIGTERM") and exits with
128 + the signal, which run() counts as a failure; a run that died otherwise leaves "running"
and a non-zero exit.

    import flagella_run
    run = flagella_run.run([flagella, "-options_file", scene, "-output_dir", out], out)
    if run.status == "stopped": print(run.reason, run.time, run.checkpoint)
"""
import contextlib
import json
import os
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from typing import NamedTuple, Optional

ENDED = {"finished": 0, "stopped": 2}  # status of a run that ended by itself: its exit code


class Run(NamedTuple):
    """How a flagella run ended; step, time and checkpoint as status.json has them."""
    exit_code: int  # negative: killed by that signal
    status: Optional[str]  # "finished", "stopped", "running" (it died), None (no status.json)
    reason: str  # the stop message, "" when finished
    step: Optional[int]
    time: Optional[float]  # s
    checkpoint: Optional[str]  # path of the checkpoint of the last stable state, or None
    wall: float  # s
    cpu: float  # s of the child and of its children (every rank of an mpiexec)

    @property
    def ended(self):
        """True if the run finished or stopped itself (with the exit code that says so)."""
        return ENDED.get(self.status) == self.exit_code


class FlagellaFailed(SystemExit):
    """A run that neither finished nor stopped itself; uncaught, it ends the script with its
    message, as sys.exit(message) does."""


def read_status(output_dir):
    """The contents of output_dir/status.json, or {} if it is missing or not complete JSON."""
    try:
        with open(os.path.join(output_dir, "status.json")) as f:
            return json.load(f)
    except (OSError, ValueError):
        return {}


def run(command, output_dir, log=None, check=True):
    """Runs command (a flagella command line writing to output_dir), waits and returns a Run.

    log: a file open for writing that takes the run's stdout and stderr; None keeps them in a
    temporary file, whose end a failure shows. check: raise FlagellaFailed unless run.ended.
    """
    status_file = os.path.join(output_dir, "status.json")
    if os.path.exists(status_file):  # left by an earlier run into output_dir
        os.remove(status_file)
    with tempfile.TemporaryFile("w+") if log is None else contextlib.nullcontext(log) as out:
        start = time.time()
        child = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT)
        _, wait_status, usage = os.wait4(child.pid, 0)  # usage: of the child and its children
        wall = time.time() - start
        child.returncode = os.waitstatus_to_exitcode(wait_status)
        s = read_status(output_dir)
        checkpoint = s.get("checkpoint")
        result = Run(child.returncode, s.get("status"), s.get("reason", ""), s.get("step"),
                     s.get("time"), os.path.join(output_dir, checkpoint) if checkpoint else None,
                     wall, usage.ru_utime + usage.ru_stime)
        if check and not result.ended:
            if log is None:
                out.seek(0)
                output = ":\n" + out.read()[-3000:]
            else:
                output = f"; see {log.name}"
            script = os.path.splitext(os.path.basename(sys.argv[0]))[0]
            raise FlagellaFailed(f"{script}: {failure(result)}: {' '.join(command)}{output}")
    return result


def failure(result):
    """What went wrong with a run that did not end by itself, in a few words."""
    if result.status is None:
        said = "no status.json (a flagella built before it wrote one?)"
    else:
        said = f"status.json says '{result.status}'"
    ended = (f"killed by signal {-result.exit_code}" if result.exit_code < 0
             else f"exit {result.exit_code}")
    return f"flagella failed ({ended}, {said})"


def read_pvd(path):
    """[(time, path of the data set)] of a .pvd collection, in the order it lists them."""
    directory = os.path.dirname(path)
    return [(float(d.get("timestep")), os.path.join(directory, d.get("file")))
            for d in ET.parse(path).iter("DataSet")]


def read_poly(path):
    """The vtkPolyData of a .vtp file (rods_<step>.vtp, markers_<step>.vtp)."""
    import vtk  # here, so that runs that read no .vtp do not load VTK
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(path)
    reader.Update()
    return reader.GetOutput()


def run_option(directory, name):
    """The value of option `name` (e.g. "-grid_n") in a run's options.txt, the options the run
    resolved, as a string; None without that option or that file."""
    try:
        with open(os.path.join(directory, "options.txt")) as f:
            return next((line.split()[1] for line in f if line.split()[:1] == [name]), None)
    except OSError:
        return None


def title(directory):
    """'CASE, N^3 grid' of a run: the last component of its directory and options.txt's -grid_n
    (the options the run resolved); only CASE without that option."""
    case = os.path.basename(os.path.normpath(os.path.abspath(directory)))
    grid = run_option(directory, "-grid_n")
    if grid is None:
        return case
    return f"{case}, {grid.replace(',', ' x ') if ',' in grid else grid + '^3'} grid"
