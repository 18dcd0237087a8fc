#!/usr/bin/env bash
# Re-measure every artifact the docs cite, one after another (the cores are shared:
# never two measurements at once), then regenerate README.md's generated tables.
# Each line is the exact command recorded in its artifact's provenance
# (tests/test_artifacts.py holds the two together). Run from the repository root with
# the venv's daedalus on PATH (e.g. PATH=.venv/bin:$PATH). Hours in all: select lines.
set -euo pipefail
A=docs/artifacts
# the evolved rules first: every experiment below uses them
rm -rf $A/evolve-lj $A/evolve-lj-occluded $A/evolve-lj-large $A/evolve-lj-large-clear $A/evolve-newtonian
daedalus evolve --law lj --population 100 --generations 100 --envs 5 --seed 1 --workers 2 --out docs/artifacts/evolve-lj --artifact docs/artifacts/evolve-lj.json
# Chapter 7's small-obstacle rules (trained with obstructed perception); copy best.json to
# agents/params/lj-occluded.json
daedalus evolve --law lj --scenario field-occluded --population 100 --generations 100 --envs 5 --seed 1 --workers 2 --out docs/artifacts/evolve-lj-occluded --artifact docs/artifacts/evolve-lj-occluded.json
# the controls of Fig 6.4 and Fig 7.2's large/large, evolved on the five-stage corridor
# they are tested on; the budget from bench evaluation's rule (docs/physics.md), the two
# side by side, one worker each; copy each best.json to agents/params/lj-large-clear.json
# and agents/params/lj-large.json
daedalus bench evaluation --artifact docs/artifacts/bench-evaluation.json
daedalus evolve --law lj --scenario corridor --scenario-set obstacles_occlusion=false --population 38 --generations 38 --envs 19 --seed 1 --workers 1 --out docs/artifacts/evolve-lj-large-clear --artifact docs/artifacts/evolve-lj-large-clear.json
daedalus evolve --law lj --scenario corridor --population 21 --generations 21 --envs 10 --seed 1 --workers 1 --out docs/artifacts/evolve-lj-large --artifact docs/artifacts/evolve-lj-large.json
daedalus evolve --law newtonian --population 100 --generations 100 --envs 5 --seed 1 --workers 2 --out docs/artifacts/evolve-newtonian --artifact docs/artifacts/evolve-newtonian.json
daedalus experiment offline --workers 2 --out docs/artifacts/experiment-offline --artifact docs/artifacts/experiment-offline.json
daedalus experiment maxelbot --out docs/artifacts/experiment-maxelbot --artifact docs/artifacts/experiment-maxelbot.json
daedalus shapes --artifact docs/artifacts/law-shapes.json
daedalus experiment online --figure all --runs 100 --workers 2 --out docs/artifacts/experiment-online --artifact docs/artifacts/experiment-online.json
# the sweeps of the silent parameters that choose their defaults (docs/physics.md)
daedalus experiment online --figure 7.2 --runs 100 --only-paired --sweep patience --workers 2 --out 'docs/artifacts/sweep-patience-{value}' --artifact 'docs/artifacts/sweep-patience-{value}.json'
daedalus experiment online --figure 7.2 --runs 100 --only-paired --sweep sigma --workers 2 --out 'docs/artifacts/sweep-sigma-{value}' --artifact 'docs/artifacts/sweep-sigma-{value}.json'
# Fig 7.2 under the earlier reading of a rules event, the reflected bounds, and the
# settings beyond the text (docs/results.md)
daedalus experiment online --figure 7.2 --runs 100 --only-paired --learner-set empty_events=restart --workers 2 --out docs/artifacts/reading-empty-restart --artifact docs/artifacts/reading-empty-restart.json
daedalus experiment online --figure 7.2 --runs 100 --only-paired --learner-set mutation_bounds=reflect --workers 2 --out docs/artifacts/reading-reflect --artifact docs/artifacts/reading-reflect.json
# where Fig 6.4's collisions come from: DAEDALUS without the panic, without the
# robot-robot mutation
daedalus experiment online --figure 6.4 --runs 30 --learner-set panic_rate=0 --workers 2 --out docs/artifacts/ablation-6.4-no-panic --artifact docs/artifacts/ablation-6.4-no-panic.json
daedalus experiment online --figure 6.4 --runs 30 --learner-set rr_rate=0 --workers 2 --out docs/artifacts/ablation-6.4-no-rr --artifact docs/artifacts/ablation-6.4-no-rr.json
daedalus experiment online --figure 7.2 --runs 100 --only-paired --learner-set mutation=range --workers 2 --out docs/artifacts/reading-mutation-range --artifact docs/artifacts/reading-mutation-range.json
daedalus experiment online --figure 7.2 --runs 100 --only-paired --learner-set left_behind_cost=0 --workers 2 --out docs/artifacts/reading-no-left-behind --artifact docs/artifacts/reading-no-left-behind.json
daedalus experiment online --figure 7.2 --runs 100 --only-paired --learner-set mutate_received=true --workers 2 --out docs/artifacts/reading-mutate-received --artifact docs/artifacts/reading-mutate-received.json
# the defaults' Fig 7.2 gain at 400 paired runs (a tighter standard error)
daedalus experiment online --figure 7.2 --runs 400 --only-paired --workers 2 --out docs/artifacts/defaults-400 --artifact docs/artifacts/defaults-400.json
# the defaults' Fig 7.2 at 30 runs (every curve; the paired gain against three standard errors)
daedalus experiment online --figure 7.2 --runs 30 --workers 2 --out docs/artifacts/fig72-30 --artifact docs/artifacts/fig72-30.json
daedalus experiment culdesac --workers 2 --out docs/artifacts/experiment-culdesac --artifact docs/artifacts/experiment-culdesac.json
daedalus bench engine --artifact docs/artifacts/bench-engine.json
daedalus bench kernel --against 8541295 --artifact docs/artifacts/bench-kernel.json
daedalus bench kernel --against 5e3e961 --artifact docs/artifacts/bench-kernel-move-piece.json
daedalus bench kernel --against 6c12eb3 --artifact docs/artifacts/bench-kernel-skip.json
daedalus bench kernel --against 48422e7 --artifact docs/artifacts/bench-kernel-package.json
daedalus bench start --artifact docs/artifacts/bench-start.json
daedalus bench tests --artifact docs/artifacts/test-suite.json
daedalus bench first-hour --artifact docs/artifacts/first-hour.json
daedalus bench distributed --counts 60,100 --ticks 300 --repeats 3 --artifact docs/artifacts/bench-distributed.json
daedalus bench scale --robots 1000 --per-process 50,100,250,500 --ticks 300 --artifact docs/artifacts/bench-scale.json
daedalus bench scale --robots 10000 --per-process 500 --ticks 300 --artifact docs/artifacts/bench-scale-10000.json
daedalus bench scale --netns --robots 1000 --ticks 100 --artifact docs/artifacts/bench-scale-netns.json
daedalus bench scale --robots 100 --per-process 1 --scenario corridor --rate 10 --ticks 300 --artifact docs/artifacts/bench-realtime-100.json
daedalus bench scale --robots 1000 --rate 10 --ticks 300 --artifact docs/artifacts/bench-realtime-1000.json
daedalus readings --docs docs/results.md --artifact docs/artifacts/readings.json
daedalus tables
# rooms joined by doors (docs/results.md section 6)
daedalus experiment rooms --runs 100 --workers 2 --pictures --out docs/artifacts/experiment-rooms --artifact docs/artifacts/experiment-rooms.json

