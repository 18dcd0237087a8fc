"""Where a distributed tick's milliseconds go, measured piece by piece in one process.

The same code paths as the world and agent processes, without the transport: the
world's serial part (visibility lists, perception, perception encode, action decode,
physics) for N robots, and one agent's decode, mind and encode, per robot; for hosts,
the columnar encode and decode of the perceptions and the actions (hosts of 100). The world is first
advanced ``warm`` ticks by its own engine, so neighbour counts are those of a running
swarm, not of the start cluster. Each piece is the best of ``repeats`` timings (the
machine is shared; the best is the least disturbed). Times in milliseconds (world, per
tick) and microseconds (agent, per robot).
"""

from __future__ import annotations

import time

import numpy as np


def _best_ms(fn, repeats: int):
    best, out = float("inf"), None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best * 1e3, out


def tick_costs(n: int, scenario_name: str = "corridor", warm: int = 50, repeats: int = 7,
               seed: int = 1) -> dict:
    from agents import params
    from agents.mind_config import mind_config_of
    from agents.mind_one import control_lists
    from agents.protocol.messages import FLAG_ACTIVE, FLAG_AT_GOAL, FLAG_DAMAGED, FLAG_HIT
    from agents.protocol.tick import ActionMsg, encode_perceptions, read_perception
    from observer.batch import env_seeds
    from world import scenario
    from world.process import World, WorldOptions, _with_visible

    sc = scenario.load(scenario_name, robots_count=n)
    rules = params.load("lj")
    w = World(WorldOptions(scenario=sc, run="costs", seed=env_seeds(seed, 1)[0],
                           rules=np.broadcast_to(rules, (n, rules.size)).copy(),
                           listen="tcp/127.0.0.1:1", expected=n))
    eng = w.engine
    eng.compiled_medium = True  # the world's path once its kernels are compiled
    for _ in range(warm):
        eng.step()
    ms_vis, vis = _best_ms(lambda: eng.visible_lists(0, sc.sensor_range), repeats)
    ms_perceive, p = _best_ms(lambda: _with_visible(eng, vis), repeats)
    flags = (p.hit * FLAG_HIT | p.damaged * FLAG_DAMAGED | p.at_goal * FLAG_AT_GOAL
             | p.active * FLAG_ACTIVE).astype(int)
    ids = list(range(n))
    ms_encode, msgs = _best_ms(lambda: encode_perceptions("costs", eng.tick, n, p, flags, ids,
                                                          {}), repeats)
    ms_adecode, views = _best_ms(lambda: [read_perception(m, "costs", k)
                                          for k, m in enumerate(msgs)], repeats)
    cfg = mind_config_of(w.cfg_map)
    genes = rules.tolist()
    ms_mind, cmds = _best_ms(lambda: [control_lists(
        cfg, genes, int(eng.spin[0, v.id]), v.vel, v.goal, v.robot_rel, v.robot_id,
        v.robot_spin, v.obstacle_rel, v.obstacle_radius, True) for v in views], repeats)
    ms_aencode, acts = _best_ms(lambda: [ActionMsg(
        "costs", eng.tick, k, c, worthiness=1000.0).encode() for k, c in enumerate(cmds)],
        repeats)
    ms_wdecode, _ = _best_ms(lambda: [ActionMsg.decode(a, "costs", n, eng.D, sc.robots_vmax)
                                      for a in acts], repeats)
    cols = _columnar_ms(eng, p, flags, ids, cmds, repeats)
    commands = np.array(cmds, np.float64)[None]
    has = np.ones((1, n), bool)
    pos0, vel0 = eng.pos.copy(), eng.vel.copy()

    def apply():
        eng.pos[:], eng.vel[:] = pos0, vel0  # the same step every repeat
        return eng.apply(commands, has)

    ms_apply, _ = _best_ms(apply, repeats)
    world = {"visibility": ms_vis, "perceive": ms_perceive, "perception_encode": ms_encode,
             "action_decode": ms_wdecode, "physics": ms_apply}
    world["serial_total"] = sum(world.values())
    # instead of perception_encode and action_decode, for hosts
    world["perception_encode_columnar"] = cols["perception_encode"]
    world["action_decode_columnar"] = cols["action_decode"]
    return {
        "robots": n, "scenario": scenario_name, "warm_ticks": warm, "repeats": repeats,
        "neighbours_mean": float(np.mean([len(v.robot_id) for v in views])),
        "world_ms": world,
        "agent_us_per_robot": {"perception_decode": ms_adecode / n * 1e3,
                               "perception_decode_columnar": cols["perception_decode"] / n * 1e3,
                               "mind": ms_mind / n * 1e3, "action_encode": ms_aencode / n * 1e3},
    }


def _columnar_ms(eng, p, flags, ids: list[int], cmds: list, repeats: int) -> dict:
    """The same perceptions and actions as hosts of 100 send them (columnar bundles,
    agents.protocol.bundle): the world's encode and decode, the host's decode (ms)."""
    from agents.protocol.bundle import (
        decode_actions,
        decode_perceptions_columnar,
        encode_actions,
        encode_perceptions_columnar,
    )
    from agents.protocol.tick import ActionMsg

    n, vmax = len(ids), eng.sc.robots_vmax
    groups = [ids[i:i + 100] for i in range(0, n, 100)]
    ms_encode, bundles = _best_ms(lambda: [encode_perceptions_columnar(
        "costs", eng.tick, "h", n, p, flags, g, {}) for g in groups], repeats)
    ms_pdecode, _ = _best_ms(lambda: [decode_perceptions_columnar(b, "costs", "h")
                                      for b in bundles], repeats)
    acts = [ActionMsg("costs", eng.tick, k, c, worthiness=1000.0) for k, c in enumerate(cmds)]
    abundles = [encode_actions("costs", eng.tick, "h", acts[i:i + 100]) for i in range(0, n, 100)]
    ms_adecode, _ = _best_ms(lambda: [decode_actions(b, "costs", "h", n, eng.D, vmax)
                                      for b in abundles], repeats)
    return {"perception_encode": ms_encode, "perception_decode": ms_pdecode,
            "action_decode": ms_adecode}
