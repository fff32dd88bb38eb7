"""The player of playback.launch: `rosbag play`, then a clean end of the launch.

A `required` rosbag player ends a launch with roslaunch's red "REQUIRED process has died!", and
leaves `/use_sim_time` true on a master the user started. This player, after a bag that played
through, removes the `/use_sim_time` that the launch set and stops the launch as Ctrl-C does. A
player that fails (a bag that cannot be read) still exits with its status: the launch is marked
`required`, so roslaunch reports that loudly, as it should. rosbag play itself exits with 0 on a
file that is not a bag, so the player opens each bag first.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading

NAME = "cad_play_bag"


def _play_arguments(argv: list[str]) -> tuple[list[str], bool]:
    """rosbag play's arguments (roslaunch's own `__name:=` / `__log:=` dropped) and --end-launch."""
    end_launch = "--end-launch" in argv
    return [a for a in argv if a != "--end-launch" and not a.startswith("__")], end_launch


def _unplayable(args: list[str]) -> str | None:
    """Why one of the bags among rosbag play's arguments cannot be played, or None."""
    import rosbag

    for arg in (a for a in args if a.endswith(".bag")):
        try:
            rosbag.Bag(arg).close()
        except (OSError, rosbag.ROSBagException) as error:
            return f"{arg}: {error}"
    return None


def _forget_sim_time() -> None:
    import rosgraph

    master = rosgraph.Master(f"/{NAME}")
    try:
        if master.hasParam("/use_sim_time"):
            master.deleteParam("/use_sim_time")
    except (OSError, rosgraph.MasterException) as error:  # the master went first: nothing stays on it
        print(f"{NAME}: could not remove /use_sim_time: {error}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    args, end_launch = _play_arguments(sys.argv[1:] if argv is None else argv)
    problem = _unplayable(args)
    if problem:
        print(f"{NAME}: cannot play {problem}", file=sys.stderr, flush=True)
        return 2
    player = subprocess.Popen(["rosbag", "play", *args])
    stopping = threading.Event()

    def forward(signum, _frame):
        stopping.set()
        if player.poll() is None:
            player.send_signal(signum)

    signal.signal(signal.SIGINT, forward)
    signal.signal(signal.SIGTERM, forward)
    code = player.wait()
    if code != 0 or stopping.is_set():
        return code  # stopped or failed: the launch ends its own way
    _forget_sim_time()
    print(f"{NAME}: the bag has played; /use_sim_time removed", flush=True)
    if end_launch:
        os.kill(os.getppid(), signal.SIGINT)  # roslaunch, our parent, shuts every node down as on Ctrl-C
        stopping.wait(timeout=30)  # its SIGINT to us: exiting earlier would read as a death
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
