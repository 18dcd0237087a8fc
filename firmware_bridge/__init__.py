"""The Maxelbot firmware bridge (thesis Chapter 8, SPEC §7).

- :mod:`firmware_bridge.gp2d12`: the SHARP GP2D12 IR sensor model (raw A/D <-> distance).
- :mod:`firmware_bridge.aplite`: AP-lite obstacle avoidance (Figs 8.5, 8.6) and the
  velocity -> motor-power mapping.
- :mod:`firmware_bridge.protocol`: the versioned byte protocol to the boards.
- :mod:`firmware_bridge.transport`: serial / pty / I²C links chosen by URL.
- :mod:`firmware_bridge.boards`: ``MotorBoard`` and ``ObstacleModule`` clients.
- :mod:`firmware_bridge.emulator`: a board emulator on a pty (kinematic robot, IR, watchdog).

See ``docs/maxelbot.md``.
"""
