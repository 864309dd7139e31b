"""``flyswatter urdf``, ``plot`` and ``view``: the URDF, a record's figure, the viewer."""

from __future__ import annotations

import argparse
import sys

from flyswatter.cli.parser import EXIT_OK, check_output_path


def urdf(args: argparse.Namespace) -> int:
    """Run ``flyswatter urdf``: the UR10 with the swatter as one URDF."""
    from flyswatter.atomic import atomic_write
    from flyswatter.errors import FlyswatterError
    from flyswatter.export.urdf import swatter_urdf

    if args.moveit and args.output is None:
        raise FlyswatterError("--moveit writes beside the URDF: give -o FILE.urdf")
    if args.output is not None:
        check_output_path("-o", args.output)
    text = swatter_urdf(package_uris=args.package_uris, inline_meshes=args.inline_meshes)
    if args.output is None:
        sys.stdout.write(text)
        return EXIT_OK
    if args.moveit:
        from flyswatter.export.moveit import write_beside

        for path in write_beside(args.output):
            print(f"for MoveIt -> {path}", file=sys.stderr)
    with atomic_write(args.output, "w", encoding="utf-8") as stream:
        stream.write(text)
    print(f"the UR10 with the swatter -> {args.output}", file=sys.stderr)
    return EXIT_OK


def view(args: argparse.Namespace) -> int:
    """Run ``flyswatter view``: serve the browser viewer until Ctrl-C."""
    from flyswatter.viewer import server  # the viewer extra

    server.serve(host=args.host, port=args.port)
    return EXIT_OK


def plot(args: argparse.Namespace) -> int:
    """Run ``flyswatter plot``: a figure of a saved record (matplotlib: the viewer extra)."""
    from flyswatter.simulation.record import load_record, load_sightings

    record = load_record(args.record)
    sightings = load_sightings(args.record)
    check_output_path("-o", args.output)
    from flyswatter.viewer.figures import write_figure

    write_figure(record, args.output, sightings=sightings)
    print(f"figure of {args.record} -> {args.output}", file=sys.stderr)
    return EXIT_OK
