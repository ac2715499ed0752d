"""Headless command line: render preset scenes or .blend files with the embedded Blender.

    python -m ocean_gerstner presets
    python -m ocean_gerstner render --preset moderate_sea --frames 1-24 --engine CYCLES \\
        --size 480x270 --samples 16 --out out/render
    python -m ocean_gerstner render --blend demo_blend/ocean_demo.blend --frames 1-48
    python -m ocean_gerstner bake --blend scene.blend --frames 1-100 --jobs 2   (bake_cli.py)

Under a real Blender the same arguments follow `--`:
    blender -b --factory-startup --python addon/ocean_gerstner/cli.py -- render --preset ...

Only the standard library is imported at module level, so `--help` and argument errors are
fast and this file also runs as a plain script (Blender's --python).
"""

import argparse
import contextlib
import glob
import os
import pathlib
import re
import sys
import tempfile
import time

ENGINES = ("CYCLES", "EEVEE")


def _frames(text):
    m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", text)
    if not m:
        raise argparse.ArgumentTypeError(f"frames = {text!r} must be A-B (e.g. 1-24) or A")
    a = int(m.group(1))
    b = int(m.group(2)) if m.group(2) is not None else a
    if b < a or b > 1_000_000:
        raise argparse.ArgumentTypeError(f"frames = {text!r}: need 0 <= A <= B <= 1000000")
    return a, b


def _size(text):
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not m:
        raise argparse.ArgumentTypeError(f"size = {text!r} must be WxH in pixels (e.g. 480x270)")
    w, h = int(m.group(1)), int(m.group(2))
    if not (4 <= w <= 16384 and 4 <= h <= 16384):
        raise argparse.ArgumentTypeError(f"size = {text!r}: W and H must be in [4, 16384]")
    return w, h


def _samples(text):
    try:
        n = int(text)
    except ValueError:
        n = None
    if n is None or not 1 <= n <= 65536:
        raise argparse.ArgumentTypeError(f"samples = {text!r} must be an integer in [1, 65536]")
    return n


def parser():
    from . import bake_cli
    from .core import models  # numpy only: the argument errors stay fast

    p = argparse.ArgumentParser(
        prog="python -m ocean_gerstner",
        description="Ocean scenes rendered with the embedded Blender.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("presets", help="list the presets (shipped and user)")
    r = sub.add_parser("render", help="render PNG frames of a preset scene or a .blend file")
    source = r.add_mutually_exclusive_group()
    source.add_argument("--preset", help="preset to build the scene from (default moderate_sea)")
    source.add_argument("--blend", type=pathlib.Path, help="render this .blend file instead")
    r.add_argument("--model", choices=models.names(), help="override the preset's wave model")
    r.add_argument(
        "--cascades",
        type=int,
        metavar="N",
        help="cascade count of the FFT Cascades model (1-4; default the preset's)",
    )
    r.add_argument(
        "--camera-height",
        type=float,
        metavar="METRES",
        help="put the preset scene's camera this high above the sea (default the preset's)",
    )
    r.add_argument(
        "--frames",
        type=_frames,
        default=None,
        help="frame range A-B (default 1-24, or the file's range with --blend)",
    )
    r.add_argument(
        "--engine",
        type=str.upper,
        choices=ENGINES,
        default=None,
        help="render engine (default CYCLES, or the file's with --blend)",
    )
    r.add_argument(
        "--size",
        type=_size,
        default=None,
        help="image size WxH in pixels (default 480x270, or the file's)",
    )
    r.add_argument(
        "--samples",
        type=_samples,
        default=None,
        help="samples per pixel (default 16, or the file's)",
    )
    r.add_argument(
        "--denoise",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="Cycles denoising (default off, or the file's with --blend)",
    )
    r.add_argument(
        "--out",
        type=pathlib.Path,
        default=pathlib.Path("out/render"),
        help="output folder for frame_####.png (default out/render)",
    )
    r.add_argument(
        "--baked",
        action="store_true",
        help="--blend: play every ocean from its bake (refused if missing or stale)",
    )
    r.add_argument(
        "--format",
        type=str.upper,
        choices=("PNG", "EXR", "MP4"),
        default="PNG",
        help="PNG frames (default), multilayer OpenEXR frames, or an MP4/H.264 preview",
    )
    bake_cli.add_parser(sub, _frames)
    return p


def _fail(message):
    print(f"ocean_gerstner: error: {message}", file=sys.stderr)
    return 1


_registered_here = False  # _ensure_registered() registered this package: exit unregisters it


def _ensure_registered():
    """Register this package unless an installed copy (the extension) already is."""
    global _registered_here
    import bpy

    if not hasattr(bpy.types.Object, "ocean_gerstner"):
        from .blender import register

        register()
        _registered_here = True


def _set_engine(scene, engine):
    """EEVEE is BLENDER_EEVEE_NEXT in Blender 4.2-4.5 and BLENDER_EEVEE from 5.0."""
    names = ("CYCLES",) if engine == "CYCLES" else ("BLENDER_EEVEE_NEXT", "BLENDER_EEVEE")
    for name in names:
        try:
            scene.render.engine = name
            return name
        except TypeError:
            continue
    raise RuntimeError(f"this Blender offers none of {', '.join(names)}")


def configure(
    scene, engine=None, size=None, samples=None, frames=None, denoise=None, file_format="PNG"
):
    """Render settings for headless CPU runs; None keeps the scene's value."""
    if engine is not None:
        _set_engine(scene, engine)
    if size is not None:
        scene.render.resolution_x, scene.render.resolution_y = size
        scene.render.resolution_percentage = 100
    if frames is not None:
        scene.frame_start, scene.frame_end = frames
    if scene.render.engine == "CYCLES":
        scene.cycles.device = "CPU"
        if denoise is not None:
            scene.cycles.use_denoising = denoise
        if samples is not None:
            scene.cycles.samples = samples
    elif samples is not None:
        scene.eevee.taa_render_samples = samples
    from .blender import output

    output.set_format(scene, file_format)
    scene.render.use_lock_interface = True


def software_gl():
    """Whether EEVEE will draw with Mesa's software rasteriser (llvmpipe): asked for by the
    environment, or Linux with no GPU render node (background Blender cannot ask the GPU)."""
    if os.environ.get("LIBGL_ALWAYS_SOFTWARE", "0") not in ("", "0"):
        return True
    if os.environ.get("GALLIUM_DRIVER") in ("llvmpipe", "softpipe"):
        return True
    return sys.platform == "linux" and not glob.glob("/dev/dri/renderD*")


@contextlib.contextmanager
def texture_filtering(scene, log=print):
    """For an EEVEE render on software GL, image textures without anisotropic filtering (the
    user preference, restored afterwards). llvmpipe's anisotropic filter costs most of a frame
    where the sea's textures meet the horizon at grazing angles: a 192×108 frame of the tropical
    swell from 2 m took 383 s with it and 44.5 s without, with a mean pixel difference of 0.3 %
    (the shader already fades textures by their stretched footprint). Blender never writes
    preferences in background mode, and a GPU keeps its filtering."""
    import bpy

    system = bpy.context.preferences.system
    old = system.anisotropic_filter
    off = scene.render.engine != "CYCLES" and old != "FILTER_0" and software_gl()
    if off:
        log("EEVEE on software GL (no GPU): anisotropic texture filtering off for this render")
        system.anisotropic_filter = "FILTER_0"
    try:
        yield
    finally:
        if off:
            system.anisotropic_filter = old


def add_ocean(**kwargs):
    """A fresh empty scene with the ocean the Add Ocean operator makes of `kwargs` (with its
    camera, sun and sky); RuntimeError if the operator refuses them."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    _ensure_registered()
    if bpy.ops.ocean_gerstner.add(**kwargs) != {"FINISHED"}:
        raise RuntimeError(f"could not add the ocean {kwargs}")
    return bpy.context.scene


def build_preset_scene(preset, model=None, cascades=None, camera_height=None):
    """A fresh empty scene with the preset's ocean, camera, sun and sky; `cascades` overrides
    the cascade count, `camera_height` (m) the camera's height."""
    import bpy

    from .blender import presets_io

    presets = presets_io.available()
    if preset not in presets:
        raise ValueError(f"unknown preset {preset!r}; available: {', '.join(sorted(presets))}")
    kwargs = {"preset": preset} if model is None else {"preset": preset, "model": model}
    if cascades is not None:
        kwargs["cascade_count"] = cascades
    scene = add_ocean(**kwargs)
    if camera_height is not None and scene.camera is not None:
        from .blender import horizon_mesh

        scene.camera.location.z = camera_height
        scene.camera.matrix_world.translation.z = camera_height  # before the next depsgraph
        ocean = bpy.context.view_layer.objects.active
        horizon_mesh.fit_camera(scene.camera, ocean.ocean_gerstner.horizon_distance)
    return scene


def open_blend(path):
    import bpy

    if not path.is_file():
        raise ValueError(f"blend = {str(path)!r} is not a file")
    _ensure_registered()  # before loading, so the load_post handler initialises the oceans
    bpy.ops.wm.open_mainfile(filepath=str(path))
    return bpy.context.scene


def describe_oceans(scene, log=print):
    """One line per ocean: its model and what the engine evaluates for the render."""
    from . import translate
    from .blender import oceans

    for obj in oceans.ocean_objects(scene):
        log(f"{obj.name}: {translate.engine_summary(obj.ocean_gerstner, render=True)}")


def render_frames(scene, out_dir, log=print):
    """Render scene.frame_start..frame_end to out_dir/frame_####.<ext> (a video: one
    frame_A-B.mp4). Each file is written into a hidden temporary folder beside it and renamed
    into place once complete."""
    import bpy

    from .blender import output

    video = output.is_video(scene)

    out_dir = pathlib.Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = pathlib.Path(tempfile.mkdtemp(prefix=".partial-", dir=out_dir))
    first, last = scene.frame_start, scene.frame_end
    total = last - first + 1
    scene.render.filepath = str(tmp / "frame_")
    scene.render.use_file_extension = True
    times = [time.perf_counter()]
    written = []

    @bpy.app.handlers.persistent
    def on_write(sc, *_args):
        frame = sc.frame_current
        src = pathlib.Path(sc.render.frame_path(frame=frame))
        dst = out_dir / src.name
        if not video:  # a video is still being written: moved once complete, below
            os.replace(src, dst)
        written.append(dst)
        times.append(time.perf_counter())
        log(f"frame {frame} ({len(written)}/{total}) {times[-1] - times[-2]:.2f} s -> {dst}")

    bpy.app.handlers.render_write.append(on_write)
    try:
        bpy.ops.render.render(animation=True)
        if video:
            movie = pathlib.Path(scene.render.frame_path(frame=first))
            os.replace(movie, out_dir / movie.name)
            written[:] = [out_dir / movie.name]
    finally:
        bpy.app.handlers.render_write.remove(on_write)
        for leftover in tmp.iterdir():
            leftover.unlink()
        tmp.rmdir()
    elapsed = times[-1] - times[0]
    frames = len(times) - 1
    log(
        f"rendered {frames} frames ({scene.render.engine}, "
        f"{scene.render.resolution_x}x{scene.render.resolution_y}) in {elapsed:.1f} s, "
        f"{elapsed / max(frames, 1):.2f} s/frame, to {out_dir}"
    )
    return written


def cmd_presets():
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    _ensure_registered()
    from .blender import presets_io

    for name, path in sorted(presets_io.available().items()):
        try:
            description = presets_io.describe(path)
        except ValueError as exc:
            description = f"(invalid: {exc})"
        print(f"{name:24s} {description}")
    return 0


def cmd_render(args):
    from . import bake_cli

    try:
        if args.blend is None and args.baked:
            raise ValueError("--baked applies to --blend files, whose oceans have bakes")
        if args.blend is not None:
            if args.model is not None or args.cascades is not None or args.camera_height:
                raise ValueError(
                    "--model, --cascades and --camera-height apply to --preset scenes, not to "
                    "--blend files"
                )
            scene = open_blend(args.blend)
            bake_cli.check_baked(scene, switch=args.baked)
            configure(
                scene, args.engine, args.size, args.samples, args.frames, args.denoise, args.format
            )
        else:
            scene = build_preset_scene(
                args.preset or "moderate_sea", args.model, args.cascades, args.camera_height
            )
            configure(
                scene,
                args.engine or "CYCLES",
                args.size or (480, 270),
                args.samples or 16,
                args.frames or (1, 24),
                bool(args.denoise),
                args.format,
            )
        if scene.camera is None:
            raise ValueError("the scene has no camera to render from")
        describe_oceans(scene)
        with texture_filtering(scene):
            render_frames(scene, args.out)
    except (ValueError, RuntimeError, OSError) as exc:
        return _fail(str(exc))
    return 0


def exit_process(code):
    """End the process with `code` the way every bpy wheel survives: unregister what this CLI
    registered (4.5 deadlocks at exit otherwise), flush, and on Blender < 5.0 leave through
    os._exit (4.2 segfaults in its own exit code even after unregister()). 5.0 exits cleanly."""
    global _registered_here
    if code is None or isinstance(code, int):
        code = int(code or 0)
    else:  # SystemExit("message"): printed, status 1, as sys.exit does
        print(code, file=sys.stderr)
        code = 1
    if _registered_here:
        _registered_here = False
        try:
            from .blender import unregister

            unregister()
        except Exception:
            import traceback

            traceback.print_exc()
            code = code or 1
    sys.stdout.flush()
    sys.stderr.flush()
    bpy = sys.modules.get("bpy")
    if bpy is not None and bpy.app.version < (5, 0, 0):
        os._exit(code)
    sys.exit(code)


def run(argv=None):
    """main() as a process: argparse's exits and uncaught errors also leave by exit_process."""
    run_as_process(main, argv)


def run_as_process(func, *args):
    """func(*args) as the whole process (the CLI, the demo builders): its return value is the
    exit status; SystemExit, Ctrl-C and uncaught errors (with their traceback) also end in
    exit_process, the exit every bpy wheel survives."""
    try:
        code = func(*args)
    except SystemExit as exc:  # argparse's errors and --help
        code = exc.code
    except KeyboardInterrupt:
        code = 130
    except Exception:  # a traceback, then the same safe exit
        import traceback

        traceback.print_exc()
        code = 1
    exit_process(code)


def cmd_bake(args):
    from . import bake_cli

    try:
        return bake_cli.run(args, open_blend, build_preset_scene)
    except (ValueError, RuntimeError, OSError) as exc:
        return _fail(str(exc))


COMMAND = "ocean_gerstner"  # blender -b -c ocean_gerstner bake|render|presets ...
_command_handle = None


def blender_command(argv):
    """`blender -b -c ocean_gerstner ARGS`: the same arguments as `python -m ocean_gerstner`."""
    try:
        return main(list(argv))
    except SystemExit as exc:  # argparse's --help and usage errors
        return exc.code if isinstance(exc.code, int) else 1


def register_command():
    """Register blender_command with Blender 4.2+'s CLI (`-c`); a no-op on older Blenders."""
    import bpy

    global _command_handle
    if _command_handle is None and hasattr(bpy.utils, "register_cli_command"):
        _command_handle = bpy.utils.register_cli_command(COMMAND, blender_command)


def unregister_command():
    import bpy

    global _command_handle
    if _command_handle is not None:
        bpy.utils.unregister_cli_command(_command_handle)
        _command_handle = None


def main(argv=None):
    if argv is None:
        argv = sys.argv[1:]
        if "--" in sys.argv:  # run by Blender: its own arguments come before "--"
            argv = sys.argv[sys.argv.index("--") + 1 :]
    args = parser().parse_args(argv)
    if args.command == "presets":
        return cmd_presets()
    if args.command == "bake":
        return cmd_bake(args)
    return cmd_render(args)


if __name__ == "__main__" and not __package__:
    # Run as a script (blender --python cli.py -- ...): import the package beside this file.
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
    from ocean_gerstner.cli import run as package_run

    package_run()
