"""``daedalus emulate maxelbot``: a Maxelbot's boards on a pty, in a scenario's world.

Serves the board protocol (docs/maxelbot.md) on a pseudo-terminal, so an agent uses
the real pyserial path: ``daedalus agent --id 7 --body maxelbot --port pty:/dev/pts/N``.
The emulated IR sensors see the scenario's obstacles and walls (this seed's layout), placed
relative to where the robot starts (``--at``, default: robot ``--robot``'s start
position), because the body's odometry starts there, heading along +x, as the world
assumes when it anchors a hardware body. World units become cm by ``/ --scale``; a
wall's thickness is twice its layout ``wall_radius``.
"""

from __future__ import annotations

import signal
import threading
from pathlib import Path

import numpy as np

from daedalus.cli.common import non_negative_int
from daedalus.cli.errors import UserError


def add_parser(sub) -> None:
    p = sub.add_parser("emulate", help="emulate a robot's boards on a pty (maxelbot)")
    p.add_argument("robot_kind", choices=["maxelbot"], help="which robot")
    p.add_argument("--scenario", default="corridor", help="scenario whose obstacles it sees")
    p.add_argument("--seed", type=int, default=None,
                   help="run seed, as daedalus run/world (default: the scenario's [world] seed)")
    p.add_argument("--robot", type=non_negative_int, default=0, help="robot id to stand in for")
    p.add_argument("--at", default=None, help="start position x,y in world units")
    p.add_argument("--scale", type=float, default=1.0, help="world units per cm")
    p.add_argument("--noise", type=float, default=2.0, help="IR noise, A/D counts")
    p.add_argument("--watchdog-ms", type=int, default=500, help="motors off after this")
    p.add_argument("--run-dir", default=None, metavar="RUN",
                   help="the run this robot will join, for the printed agent command's "
                        "--credentials (default: your only live run, if there is one)")
    p.set_defaults(func=main)


def agent_hint(robot: int, path: str, run_dir: str | None) -> str:
    """The ``daedalus agent`` command that joins these boards to a run, credentials
    included: ``run_dir``'s, else this user's only live run's, else a placeholder."""
    from daedalus import run_registry
    from daedalus.cli.security_opts import _config_endpoint, _config_run

    base = f"daedalus agent --id {robot} --body maxelbot --port pty:{path}"
    if run_dir is None:
        live = run_registry.live()
        if len(live) == 1:
            run_dir = str(live[0].run_dir)
            base += f" --run {live[0].run} --connect {live[0].endpoint}"
    elif Path(run_dir).is_dir():
        run, listen = _config_run(Path(run_dir)), _config_endpoint(Path(run_dir))
        base += (f" --run {run}" if run else "") + (f" --connect {listen}" if listen else "")
    if run_dir is None:
        return (f"{base} --credentials RUN_DIR/credentials (the directory of the run it "
                "joins; give --run-dir here to have it filled in, or nothing for a run "
                "started --insecure)")
    return f"{base} --credentials {Path(run_dir) / 'credentials'}"


def layout_geometry(lay, at, scale: float) -> tuple[list[tuple], list[tuple]]:
    """The layout's obstacles ``(x, y, r)`` and walls ``(x1, y1, x2, y2, thickness)`` in cm,
    relative to ``at`` (world units); ``scale`` world units per cm. Layouts without walls
    (``lay.walls`` absent or None) give none."""
    at = np.asarray(at, dtype=np.float64)[:2]
    obs = [((o[0] - at[0]) / scale, (o[1] - at[1]) / scale, r / scale)
           for o, r in zip(lay.obstacles, lay.radii)]
    walls = getattr(lay, "walls", None)
    if walls is None or len(walls) == 0:
        return obs, []
    walls = np.asarray(walls, dtype=np.float64).reshape(-1, 4)
    radius = getattr(lay, "wall_radius", None)
    radius = np.broadcast_to(np.asarray(0.0 if radius is None else radius, dtype=np.float64),
                             (len(walls),))
    rel = (walls - np.tile(at, 2)) / scale
    return obs, [(*(float(v) for v in w), float(2.0 * r / scale)) for w, r in zip(rel, radius)]


def main(args) -> int:
    from firmware_bridge.emulator import Emulator
    from observer.batch import env_seeds
    from world import scenario
    from world.generator import generate

    sc = scenario.load(args.scenario)
    if args.seed is None:
        args.seed = sc.world_seed
    if args.robot >= sc.robots_count:
        raise UserError(f"--robot {args.robot}: the scenario has robots 0..{sc.robots_count - 1}")
    if args.scale <= 0:
        raise UserError("--scale must be > 0")
    lay = generate(sc, env_seeds(args.seed, 1)[0])
    if args.at:
        try:
            at = np.array([float(v) for v in args.at.split(",")][:2])
        except ValueError:
            raise UserError(f"--at {args.at!r}: expected x,y") from None
    else:
        at = lay.start[args.robot, :2]
    obs, walls = layout_geometry(lay, at, args.scale)
    emu = Emulator(obs, (0.0, 0.0, 0.0), args.noise, args.watchdog_ms, realtime=True,
                   seed=args.seed, walls=walls)
    done = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):  # before the path is printed: a client
        signal.signal(sig, lambda *_: done.set())  # may stop us as soon as it reads it
    path = emu.start()
    print(f"{path}\nmaxelbot boards on {path} ({len(obs)} obstacles, {len(walls)} walls of "
          f"{sc.world_name} seed {args.seed}, robot {args.robot} at "
          f"{at.round(1).tolist()}); connect with:\n"
          f"  {agent_hint(args.robot, path, args.run_dir)}", flush=True)
    try:
        while not done.wait(1.0):
            pass
    finally:
        emu.stop()
    return 0
