"""``monorail video``: an MP4 of one scenario, the controlled train with its passive twin beside it.

The env steps a passive twin (``comfort_baseline="passive_twin"``, the v1 ids' default, turned on
here for every id): the same train with passive dampers on the same beam realisation. The picture
cannot show one beam twice, so the twin is drawn on a second beam ``TWIN_OFFSET_M`` to the side
(a drawing offset, not a line's track spacing), tinted orange, from its own simulated state. The
MP4 is encoded by imageio's ffmpeg plugin (the ``video`` extra: imageio and imageio-ffmpeg, which
ships its ffmpeg binary) into a temporary file beside ``--out`` and moved onto it at the end, so
the file is written whole or not at all.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path
from typing import Any

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    # headless (no display to open a window on): MuJoCo's EGL backend, read when mujoco is first imported
    os.environ["MUJOCO_GL"] = "egl"

from .envs.rendering import CAMERA_NAMES, DEFAULT_CAMERA, MAX_RENDER_HEIGHT, MAX_RENDER_WIDTH  # noqa: E402

#: ``track_class`` that keeps the id's own (None is a smooth beam); ``speed_kmh=None`` keeps its speed.
ID_DEFAULT = "id"
#: Frame rate of the MP4 (frames per second): every round(1 / (fps * env.dt)) control steps is drawn.
DEFAULT_FPS = 25.0
#: Frame size (pixels): multiples of 16, as H.264 encoders want without padding.
DEFAULT_WIDTH, DEFAULT_HEIGHT = 1024, 576


def _need_encoder() -> Any:
    """imageio's v2 API with its ffmpeg plugin, or an ImportError naming the extra."""
    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg  # noqa: F401 - the plugin's binary
    except ImportError as exc:
        raise ImportError("monorail video needs imageio and imageio-ffmpeg: pip install 'monorail-env[video]'") \
            from exc
    return imageio


def _env_and_policy(env_id: str, controller: str, speed_kmh: float | None, track_class: str | None, duration_s: float,
                    width: int, height: int) -> tuple[Any, Any]:
    """The env of ``env_id`` with the controller's kwargs, a passive twin and a visual model, and the
    controller's policy (None: action 0), as ``monorail evaluate`` builds them (agents.fixed)."""
    import gymnasium as gym

    import monorail_env  # noqa: F401 - registers the ids

    from .agents import fixed
    from .agents.train import ALGOS, SB3Policy

    kwargs: dict[str, Any] = {"episode_duration": duration_s, "render_mode": "rgb_array", "width": width,
                              "height": height, "comfort_baseline": "passive_twin", "info_level": "minimal"}
    if speed_kmh is not None:
        kwargs["speed_kmh"] = speed_kmh
    if track_class != ID_DEFAULT:
        kwargs["track_class"] = track_class
    record = None
    if fixed.is_fixed(controller):
        kwargs.update(fixed.env_kwargs_for(controller))
    elif controller.split(":", 1)[0] in ALGOS:
        record = SB3Policy(controller.split(":", 1)[1])
        kwargs = {**record.env_kwargs, **kwargs}
    else:
        fixed.env_kwargs_for(controller)  # raises, naming the controllers
    env = gym.make(f"monorail_env:{env_id}", max_episode_steps=-1, **kwargs)
    return env, record


def _checked(out: str | os.PathLike[str], width: int, height: int, fps: float, duration_s: float) -> Path:
    """``out`` as a Path, or a ValueError naming the first setting out of range."""
    for name, value, hi in (("width", width, MAX_RENDER_WIDTH), ("height", height, MAX_RENDER_HEIGHT)):
        if not isinstance(value, int) or not 16 <= value <= hi or value % 2:
            raise ValueError(f"{name} = {value!r}: expected an even whole number of pixels in 16-{hi}")
    if not (isinstance(fps, int | float) and 1.0 <= fps <= 100.0):
        raise ValueError(f"fps = {fps!r}: expected 1-100 frames per second")
    if not (isinstance(duration_s, int | float) and 0.0 < duration_s <= 600.0):
        raise ValueError(f"duration_s = {duration_s!r}: expected more than 0 and at most 600 s")
    path = Path(out)
    if path.suffix.lower() not in (".mp4", ".png"):
        raise ValueError(f"out = {str(out)!r}: expected a path ending in .mp4 (a video) or .png (its last frame)")
    if not path.parent.is_dir():
        raise ValueError(f"out = {str(out)!r}: its folder {str(path.parent)!r} does not exist")
    return path


def write_video(out: str | os.PathLike[str], env_id: str = "MonorailTrain-v1", controller: str = "passive",
                speed_kmh: float | None = None, track_class: str | None = ID_DEFAULT, seed: int = 0,
                duration_s: float = 10.0,
                camera: str | None = None, width: int = DEFAULT_WIDTH, height: int = DEFAULT_HEIGHT,
                fps: float = DEFAULT_FPS, twin: bool = True, caption: bool = True,
                progress: bool = True) -> dict[str, Any]:
    """Write the MP4 of ``controller`` on ``env_id`` (speed and class the id's unless given) to ``out``,
    or with ``out`` ending in .png the still of its last frame (the README's picture); returns what
    was written (path, frames, fps, seconds simulated, whether the episode terminated early)."""
    import numpy as np
    from tqdm import tqdm

    from .agents import fixed
    from .envs.rendering import TrainRenderer, check_camera_name

    camera = check_camera_name(camera)
    out = _checked(out, width, height, fps, duration_s)
    suffix = out.suffix.lower()
    still = suffix == ".png"
    imageio = _need_encoder() if not still else None

    env, record = _env_and_policy(env_id, controller, speed_kmh, track_class, duration_s, width, height)
    u = env.unwrapped
    obs, _ = env.reset(seed=seed)
    policy = fixed.make_policy(controller, env) if record is None else record
    if hasattr(policy, "bind"):
        policy.bind(env)
    if policy is not None and hasattr(policy, "reset"):
        policy.reset()
    every = max(1, round(1.0 / (fps * u.dt)))
    fps_out = 1.0 / (every * u.dt)
    sim = u.simulator
    # the env's passive twin (comfort_baseline="passive_twin" above): stepped with the train by the env
    twin_sim = u._twin if twin else None
    renderer = TrainRenderer(sim, width, height, camera)
    label = "controlled\npassive twin" if twin_sim is not None else "controlled"
    where = f"{controller} (white, front)\npassive (orange, behind)" if twin_sim is not None else controller
    label += "\nscenario\ntime"
    scenario = f"{env_id}, {u.settings.speed_kmh:g} km/h, class {u.settings.track_class}, seed {seed}"
    zero = np.zeros(env.action_space.shape, np.float32)
    n_steps = int(round(duration_s / u.dt))
    frames, ended_early, steps = 0, False, 0

    def frame() -> np.ndarray:
        text = (label, f"{where}\n{scenario}\n{sim.time_s:.2f} s") if caption else None
        return renderer.render(sim, twin_sim, text)

    fd, tmp_name = tempfile.mkstemp(prefix=f".{out.stem}.", suffix=suffix, dir=out.parent)
    os.close(fd)
    try:
        writer = None if imageio is None else imageio.get_writer(
            tmp_name, format="FFMPEG", mode="I", fps=fps_out, codec="libx264", quality=8, macro_block_size=2,
            ffmpeg_log_level="error")
        try:
            if writer is not None:
                writer.append_data(frame())
                frames += 1
            for steps in tqdm(range(1, n_steps + 1), desc="monorail video", unit="step", disable=not progress):
                action = zero if policy is None else policy.predict(obs)[0]
                obs, _, terminated, truncated, _ = env.step(action)
                if writer is not None and steps % every == 0:
                    writer.append_data(frame())
                    frames += 1
                if terminated or truncated:
                    ended_early = bool(terminated)
                    break
            if writer is None:
                import imageio.v3 as iio

                iio.imwrite(tmp_name, frame(), extension=".png")
                frames = 1
        finally:
            if writer is not None:
                writer.close()
            renderer.close()
            env.close()
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_name, 0o666 & ~umask)  # mkstemp's file is private; the output is an ordinary file
        os.replace(tmp_name, out)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise
    return {"path": str(out), "frames": frames, "fps": fps_out, "simulated_s": steps * u.dt,
            "terminated": ended_early, "camera": camera, "twin": twin_sim is not None}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="monorail video", description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="MonorailTrain-v1", help="registered id (default MonorailTrain-v1)")
    p.add_argument("--controller", default="passive",
                   help="passive, mr_off, lqr_oracle, a classical law (e.g. modal_skyhook), ppo:<run>, sac:<run>, "
                        "tqc:<run> or crossq:<run>")
    p.add_argument("--speed-kmh", type=float, default=None, help="set speed (default: the id's)")
    p.add_argument("--track-class", default=ID_DEFAULT,
                   help='ISO 8608 class A-E, or "none" for a smooth beam (default: the id\'s)')
    p.add_argument("--seed", type=int, default=0, help="the beam realisation's reset seed")
    p.add_argument("--duration-s", type=float, default=10.0, help="simulated seconds (after the settle)")
    p.add_argument("--camera", default=DEFAULT_CAMERA, choices=CAMERA_NAMES)
    p.add_argument("--width", type=int, default=DEFAULT_WIDTH, help="pixels, even")
    p.add_argument("--height", type=int, default=DEFAULT_HEIGHT, help="pixels, even")
    p.add_argument("--fps", type=float, default=DEFAULT_FPS, help="frames per second of the MP4")
    p.add_argument("--no-twin", action="store_true", help="leave the passive twin out of the picture")
    p.add_argument("--no-caption", action="store_true", help="no text over the picture")
    p.add_argument("--out", default="monorail.mp4",
                   help="the MP4 to write (replaced whole at the end), or a .png for the last frame only")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    track_class = None if args.track_class.lower() == "none" else args.track_class
    result = write_video(args.out, env_id=args.env, controller=args.controller, speed_kmh=args.speed_kmh,
                         track_class=track_class, seed=args.seed, duration_s=args.duration_s, camera=args.camera,
                         width=args.width, height=args.height, fps=args.fps, twin=not args.no_twin,
                         caption=not args.no_caption, progress=not args.no_progress)
    end = " (the episode terminated early)" if result["terminated"] else ""
    what = "the last frame" if result["path"].lower().endswith(".png") else \
        f"{result['frames']} frames at {result['fps']:g} fps"
    print(f"wrote {result['path']}: {what}, {result['simulated_s']:.2f} s simulated{end}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
