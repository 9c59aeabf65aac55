"""The commands beyond the paper's three runs: ``vnav rooms`` (random rooms to scenario files), ``vnav study
--rooms N`` (both strategies over them, to statistics), ``vnav tune`` (gains over rooms) and ``vnav gainset``
(one gain set for every claim of section 4): their options and commands."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .study.rooms import Knobs

#: the knob options: option -> (Knobs field, nargs, help)
KNOB_OPTIONS = {
    "--obstacles": ("obstacles", None, "cylinders per room"),
    "--radius": ("radius_m", 2, "their radii, m (LOW HIGH)"),
    "--tall": ("tall", None, "share of tall obstacles, which can hide the landmark (0-1)"),
    "--low-height": ("low_height_m", None, "height of a low obstacle, m (under the landmark's lowest corner)"),
    "--tall-height": ("tall_height_m", 2, "heights of a tall one, m (LOW HIGH, above the landmark's top)"),
    "--lateral": ("lateral_m", None, "obstacle centres at most this far from the straight way to the goal, m"),
    "--distance": ("distance_m", 2, "the landmark's distance from the start, m (LOW HIGH)"),
    "--bearing": ("bearing_deg", None, "the landmark's bearing from the start heading, at most, deg"),
    "--pan": ("pan_deg", None, "the initial pan off the landmark's direction, at most, deg"),
    "--clear": ("clear_px", None, "no tall obstacle this near the features in the image at the start, px (150, "
                                  "the models' D+: the start outside every envelope of the image too)"),
    "--room-t-end": ("t_end", None, "end time of each room's runs, s"),
}


METAVARS = {"obstacles": "N", "tall": "SHARE", "low_height_m": "M", "lateral_m": "M", "bearing_deg": "DEG",
            "pan_deg": "DEG", "clear_px": "PX", "t_end": "S"}


def add_knobs(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("room knobs (vnav.study.rooms.Knobs)")
    defaults = Knobs()
    for option, (field, nargs, text) in KNOB_OPTIONS.items():
        default = getattr(defaults, field)
        shown = " ".join(map(str, default)) if isinstance(default, tuple) else default
        group.add_argument(option, dest=f"knob_{field}", type=int if field == "obstacles" else float, nargs=nargs,
                           metavar=("LOW", "HIGH") if nargs else METAVARS.get(field, "X"),
                           help=f"{text} (default {shown})")
    parser.add_argument("--seed", type=int, default=0, help="the rooms' seed: room i depends on it and i only "
                                                            "(default 0)")


def knobs_of(args) -> Knobs:
    """The knobs the options give; a usage error naming each knob no room can have."""
    changes = {}
    for _, (field, nargs, _) in KNOB_OPTIONS.items():
        value = getattr(args, f"knob_{field}")
        if value is not None:
            changes[field] = tuple(value) if nargs else value
    knobs = Knobs(**changes)
    options = {field: option for option, (field, _, _) in KNOB_OPTIONS.items()}
    problems = [f"{options[line.split(':')[0]]}{line[line.index(':'):]}" for line in knobs.problems()]
    if problems:   # each named by its option, not by the field of Knobs
        args.parser.error("; ".join(problems))
    return knobs


def cmd_rooms(args) -> int:
    from .study.rooms import generate, write_rooms
    knobs = knobs_of(args)
    if args.count < 0:
        args.parser.error(f"COUNT: a whole number of rooms >= 0, got {args.count}")
    paths = write_rooms(generate(args.count, args.seed, knobs), args.out)
    print(f"{len(paths)} rooms in {args.out}/ (seed {args.seed}): vnav run {paths[0] if paths else 'ROOM.yaml'}, "
          f"or vnav study --rooms {args.count} --seed {args.seed} for both strategies over them")
    return 0


def study_command(rooms: int, seed: int, controls, knobs: Knobs, params: dict | None = None) -> str:
    """The command that makes this study again, wherever its files go: the rooms, the seed, the controls, the
    parameters set and the knobs that are not the defaults (not --out, --docs, --jobs: they change where, not
    what)."""
    parts = [f"vnav study --rooms {rooms}", f"--seed {seed}", "--control " + " ".join(controls),
             *(f"--set {name}={value:g}" for name, value in (params or {}).items()), *knob_options(knobs)]
    return " ".join(parts)


def knob_options(knobs: Knobs) -> list[str]:
    """The options that draw rooms with ``knobs``: one per knob that is not the default, as the command line
    gives it."""
    defaults, parts = Knobs(), []
    for option, (field, nargs, _) in KNOB_OPTIONS.items():
        value = getattr(knobs, field)
        if value != getattr(defaults, field):
            parts.append(f"{option} {' '.join(f'{v:g}' for v in value) if nargs else f'{value:g}'}")
    return parts


def cmd_study(args) -> int:
    from hybrid.outputs import json_text, write_text
    from .study.roomreport import failure_figures, figure_clutter, report, view_figure
    from .cli import check_parameters
    from .study.roomstudy import CONTROLS, STRATEGIES, run_study
    from .study.sweep import SweepInterrupted
    knobs = knobs_of(args)
    if args.rooms < 1:
        args.parser.error(f"--rooms: a whole number of rooms >= 1, got {args.rooms}")
    controls = args.control or list(CONTROLS)
    params = dict(args.set or [])
    check_parameters(args.parser, params, STRATEGIES)
    try:
        study, tables = run_study(args.rooms, args.out, seed=args.seed, knobs=knobs, controls=controls, jobs=args.jobs,
                                  dask=args.dask, resume=args.resume, progress=not args.quiet, params=params)
    except SweepInterrupted as stop:
        print(f"vnav study: {stop}; their rows are written, vnav study ... --resume makes the others",
              file=sys.stderr)
        return 130
    command = study_command(args.rooms, args.seed, controls, knobs, params)
    study["command"] = command
    folder = Path(args.docs or args.out)
    (folder / "figures").mkdir(parents=True, exist_ok=True)
    figure_clutter(study, folder / "figures" / "rooms_clutter.png")
    figures = {"Share of rooms reached against the number of tall obstacles (95 % intervals)":
               "figures/rooms_clutter.png"}
    first = controls[0]   # failures drawn from the first control's runs
    figures.update(failure_figures(tables[first], Path(args.out) / "rooms", folder, CONTROLS[first]))
    figures.update(view_figure(study, Path(args.out) / "rooms", folder))
    write_text(Path(args.out) / "rooms.json", json_text(study))
    write_text(folder / "rooms.md", report(study, command, figures))
    if args.docs:   # beside the report: results.md reads its numbers from it
        write_text(folder / "rooms.json", json_text(study))
    for control, summary in study["controls"].items():
        for strategy, s in summary["strategies"].items():
            low, high = s["interval"]
            print(f"{control:10s} {strategy:10s} arrived {s['arrived']}/{s['runs']} ({100 * s['rate']:.1f} %, "
                  f"95 % interval {100 * low:.1f}-{100 * high:.1f} %)")
    print(f"report: {folder / 'rooms.md'}; rows: {args.out}/runs_<control>.csv")
    return 0


def cmd_tune(args) -> int:
    from hybrid.outputs import json_text, write_text
    from .study.sweep import SweepInterrupted
    from .study.tune import parse_space, report, tune
    knobs = knobs_of(args)
    try:
        space = parse_space(args.space) if args.space else None
    except ValueError as exc:
        args.parser.error(str(exc))
    hold = {"continuous": None, "100ms": 0.1}[args.control]
    try:
        result = tune(args.rooms, args.test_rooms, args.out, space=space, samples=args.samples, seed=args.seed,
                      knobs=knobs, strategies=args.strategy, hold=hold, objective=args.objective,
                      jobs=args.jobs, dask=args.dask, resume=args.resume, progress=not args.quiet)
    except SweepInterrupted as stop:
        print(f"vnav tune: {stop}; their rows are written, vnav tune ... --resume makes the others", file=sys.stderr)
        return 130
    except ValueError as exc:
        args.parser.error(str(exc))
    command = " ".join(["vnav tune", f"--rooms {args.rooms}", f"--test-rooms {args.test_rooms}",
                        f"--samples {args.samples}", f"--seed {args.seed}", f"--control {args.control}",
                        f"--objective {args.objective}", "--strategy " + " ".join(args.strategy),
                        *(["--space " + " ".join(args.space)] if args.space else []), *knob_options(knobs)])
    result["command"] = command
    folder = Path(args.docs or args.out)
    folder.mkdir(parents=True, exist_ok=True)
    write_text(Path(args.out) / "tune.json", json_text(result))
    if args.docs:   # beside the report: results.md reads its numbers from it
        write_text(folder / "tune.json", json_text(result))
    write_text(folder / "tuning.md", report(result, command))
    for k, measured in enumerate(result["test"]):
        low, high = measured["interval"]
        name = "defaults" if k == len(result["test"]) - 1 else "chosen  "
        print(f"{name} arrived {measured['arrived']}/{measured['runs']} test runs ({100 * measured['rate']:.1f} %, "
              f"95 % interval {100 * low:.1f}-{100 * high:.1f} %)")
    print(f"report: {folder / 'tuning.md'}; rows: {args.out}/train.csv, {args.out}/test.csv")
    return 0


def cmd_gainset(args) -> int:
    from hybrid.outputs import json_text, write_text
    from .study.beyond import FILES
    from .study.gainreport import FIGURE, figure, headline, report
    from .study.gainset import check_arguments, search
    from .study.tune import parse_space
    folder = Path(args.docs or args.out)
    figures = folder / "figures" if args.docs else folder
    try:
        space = check_arguments(args.samples, args.refine, parse_space(args.space) if args.space else None)
    except ValueError as exc:
        args.parser.error(str(exc))
    for option, where in (("--docs" if args.docs else "--out", figures), ("--out", Path(args.out))):
        try:   # before the runs: a folder that cannot be made must not cost a search
            where.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            args.parser.error(f"{option} {args.docs if option == '--docs' else args.out}: cannot make the folder "
                              f"{where} ({exc.strerror}); give a folder that can be written")
    try:
        result = search(args.samples, Path(args.out), refine=args.refine, seed=args.seed, space=space,
                        jobs=args.jobs, resume=args.resume, progress=not args.quiet)
    except ValueError as exc:
        args.parser.error(str(exc))
    except KeyboardInterrupt:
        print(f"vnav gainset: interrupted; the finished runs are kept in {args.out}/runs, vnav gainset ... --resume "
              "makes only the others", file=sys.stderr)
        return 130
    result["command"] = " ".join(["vnav gainset", f"--samples {args.samples}", f"--refine {args.refine}",
                                  f"--seed {args.seed}", *(["--space " + " ".join(args.space)] if args.space else [])])
    write_text(Path(args.out) / "gainset.json", json_text(result))
    figure(result, figures / FIGURE)
    link = f"figures/{FIGURE}" if args.docs else FIGURE
    write_text(folder / "gainset.md", report(result, result["command"], link))
    if args.docs:   # the headline results.md reads (the whole result, 0.3 MB, stays in --out)
        write_text(folder / FILES["gainset"], json_text(headline(result)))
    print(f"{result['samples']} + {result['refine']} settings, {result['runs']} runs ({result['runs_reused']} read "
          f"back); report: {folder / 'gainset.md'}")
    return 0


def cmd_views(args) -> int:
    """Could any motion keep the landmark in view from the start to the goal (vnav.study.visibility)?"""
    from .scenario import load_scenario
    from .study.visibility import KEPT, goal_centre, kept_path, verdict, view_grids
    if not 0.01 <= args.cell <= 0.5:
        args.parser.error(f"--cell: the side of a cell in metres, from 0.01 to 0.5, got {args.cell:g}")
    if args.out and not Path(args.out).resolve().parent.is_dir():
        args.parser.error(f"--out {args.out}: the folder {Path(args.out).resolve().parent} does not exist; "
                          "give a file in a folder that does")
    scene = load_scenario(args.scenario)
    grids = view_grids(scene, args.cell)
    found = verdict(grids, scene.start[:2], goal_centre(scene))
    if args.out:
        from .study.plots import figure_views
        path = kept_path(grids, scene.start[:2], goal_centre(scene)) if found == KEPT else None
        figure_views([(f"{scene.name}: {found}", scene, grids, path)], args.out)
    print(f"{scene.name}: {found}" + (f" (map: {args.out})" if args.out else ""))
    return 0


def add_parsers(sub, jobs_type, jobs_help: str) -> None:
    _add_rooms(sub)
    _add_study(sub, jobs_type, jobs_help)
    _add_tune(sub, jobs_type, jobs_help)
    _add_gainset(sub, jobs_type, jobs_help)


def _add_workers(parser, jobs_type, jobs_help: str, resume_help: str) -> None:
    """The options of a command whose runs go to worker processes or a Dask cluster, and resume."""
    parser.add_argument("--jobs", type=jobs_type, default=None, help=jobs_help)
    parser.add_argument("--dask", metavar="ADDRESS", help="run on a Dask scheduler instead (pip install -e '.[dask]')")
    parser.add_argument("--resume", action="store_true", help=resume_help)
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def _add_rooms(sub) -> None:
    """``vnav rooms`` (the generator) and ``vnav views`` (a room's verdict)."""
    rooms = sub.add_parser("rooms", help="draw random rooms under the paper's assumptions, to scenario files")
    rooms.add_argument("count", type=int, help="how many rooms")
    rooms.add_argument("--out", default="rooms", help="the folder of the scenario files (default rooms)")
    add_knobs(rooms)
    rooms.set_defaults(run=cmd_rooms, parser=rooms)

    views = sub.add_parser("views", help="could any motion keep the landmark in view from the start to the goal, "
                                         "out of every ξ-? (the room's side of a Remark-1 stop)")
    views.add_argument("scenario", help="a built-in scenario (vnav scenarios) or a scenario file")
    views.add_argument("--out", default=None, metavar="PNG", help="draw the cells in view and the motion found")
    views.add_argument("--cell", type=float, default=0.05, metavar="M", help="the side of a cell, m (default 0.05)")
    views.set_defaults(run=cmd_views, parser=views)


def _add_study(sub, jobs_type, jobs_help: str) -> None:
    from .cli import assignment   # vnav.cli calls this: imported here, once it is whole
    study = sub.add_parser("study", help="both strategies over random rooms: success rates, paired outcomes, "
                                         "every failure classified")
    study.add_argument("--rooms", type=int, required=True, metavar="N", help="how many rooms to draw and run")
    study.add_argument("--control", nargs="+", choices=("continuous", "100ms"), default=None,
                       help="continuous control, the paper's 100 ms hold, or both (default both)")
    study.add_argument("--out", default="out/rooms", help="rooms, row tables, rooms.json, rooms.md (default "
                                                          "out/rooms)")
    study.add_argument("--docs", default=None, help="write rooms.md and its figure here instead (--docs docs: "
                                                    "the committed report)")
    _add_workers(study, jobs_type, jobs_help, "continue an interrupted study of the same --out: only the runs its "
                                              "tables lack are made")
    study.add_argument("--set", action="append", type=assignment, metavar="NAME=VALUE",
                       help="a model parameter for every run instead of the models' value, e.g. --set tau_ca=10 "
                            "(repeatable)")
    add_knobs(study)
    study.set_defaults(run=cmd_study, parser=study)


def _add_tune(sub, jobs_type, jobs_help: str) -> None:
    from .study.tune import DEFAULT_SPACE, OBJECTIVES
    tune = sub.add_parser("tune", help="search the gains over random rooms; measure the best on rooms it did not "
                                       "see")
    tune.add_argument("--rooms", type=int, default=40, metavar="N", help="training rooms (default 40)")
    tune.add_argument("--test-rooms", type=int, default=100, metavar="M",
                      help="rooms the search never sees, where the chosen gains and the defaults are measured "
                           "(default 100)")
    tune.add_argument("--samples", type=int, default=16, help="settings tried, the defaults among them (default 16)")
    tune.add_argument("--space", nargs="+", metavar="NAME=LOW:HIGH",
                      help="the ranges searched (default " + " ".join(f"{n}={lo:g}:{hi:g}"
                                                                       for n, (lo, hi) in DEFAULT_SPACE.items()) + ")")
    tune.add_argument("--objective", choices=sorted(OBJECTIVES), default="acceleration",
                      help="after the success rate: " + "; ".join(f"{k}: {v[1]}" for k, v in OBJECTIVES.items())
                           + " (default acceleration)")
    tune.add_argument("--strategy", nargs="+", choices=("convex", "dynamical"), default=["convex", "dynamical"],
                      help="the strategies the same gains must serve (default both)")
    tune.add_argument("--control", choices=("continuous", "100ms"), default="continuous",
                      help="continuous control or the paper's 100 ms hold (default continuous)")
    tune.add_argument("--out", default="out/tune", help="rooms, train.csv, test.csv, tune.json, tuning.md "
                                                        "(default out/tune)")
    tune.add_argument("--docs", default=None, help="write tuning.md here instead (--docs docs: the committed one)")
    _add_workers(tune, jobs_type, jobs_help, "continue an interrupted search of the same --out")
    add_knobs(tune)
    tune.set_defaults(run=cmd_tune, parser=tune)


def _add_gainset(sub, jobs_type, jobs_help: str) -> None:
    from .study.gainset import ANCHORS, SPACE
    gainset = sub.add_parser("gainset", help="search one gain set under which every claim of section 4 holds; map "
                                             "where each claim holds")
    gainset.add_argument("--samples", type=int, default=120, help="settings judged: the defaults, the stiff set and "
                                                                  "a Latin hypercube (default 120)")
    gainset.add_argument("--refine", type=int, default=48, metavar="N",
                         help=f"then N settings drawn around the {ANCHORS} best of those (default 48; 0: none)")
    gainset.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    gainset.add_argument("--space", nargs="+", metavar="NAME=LOW:HIGH",
                         help="the ranges searched (default " + " ".join(f"{n}={lo:g}:{hi:g}"
                                                                          for n, (lo, hi) in SPACE.items()) + ")")
    gainset.add_argument("--out", default="out/gainset", help="the runs kept, gainset.json, gainset.md and its "
                                                              "map (default out/gainset)")
    gainset.add_argument("--docs", default=None, help="write gainset.md and its map here instead (--docs docs: "
                                                      "the committed report)")
    gainset.add_argument("--jobs", type=jobs_type, default=None, help=jobs_help)
    gainset.add_argument("--resume", action="store_true", help="continue an interrupted search of the same --out: "
                                                               "the runs kept there are read back")
    gainset.add_argument("--quiet", action="store_true", help="no progress bar")
    gainset.set_defaults(run=cmd_gainset, parser=gainset)
