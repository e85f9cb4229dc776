"""CLI commands of the live loop: ``live``, ``telemetry-replay``, ``rig-sim``."""

from __future__ import annotations

import click

from stewart_fapc.cli.common import SCENARIO_HELP, engine_option, fail, load_variant

ADDRESS_HELP = "udp://HOST:PORT (HOST an IPv4 address; 127.0.0.1 unless given)"


def _address(text, option):
    from stewart_fapc.live.endpoints import AddressError, is_loopback, parse_address

    try:
        address = parse_address(text, option)
    except AddressError as error:
        fail(error)
    if not is_loopback(address):
        click.echo(f"note: {option} {address} is not a loopback address: packets from the "
                   "network are accepted there", err=True)
    return address


@click.command("live")
@click.option("--scenario", "scenario_path", default=None, help=SCENARIO_HELP)
@click.option("--preset", default=None, help="controller preset: default, paper, tuned or a YAML path")
@click.option("--telemetry", "telemetry", required=True,
              help=f"where to receive the telemetry, {ADDRESS_HELP}")
@click.option("--telemetry-peer", default=None,
              help="accept telemetry only from this sender address, udp://HOST:PORT")
@click.option("--rig", default="sim", show_default=True,
              help="'sim' (the simulated plant in this process) or the rig's udp://HOST:PORT")
@click.option("--rig-bind", default=None,
              help="local address for the rig link (required for a non-loopback rig)")
@click.option("--rig-wait", type=float, default=2.0, show_default=True,
              help="ms to wait each tick for the rig's strokes before holding the command")
@click.option("--meshcat", is_flag=True, help="show the platform live in Meshcat (Drake engine)")
@click.option("--duration", type=float, default=60.0, show_default=True,
              help="wall-clock seconds of running before the park")
@click.option("--soft-start", type=float, default=3.0, show_default=True,
              help="s from the parked pose to neutral")
@click.option("--return-time", type=float, default=0.39, show_default=True,
              help="s of the watchdog's return to neutral (a quintic from the frozen pose)")
@click.option("--feedforward", type=click.Choice(["inverse-dynamics", "none", "preset"]),
              default="inverse-dynamics", show_default=True,
              help="the controller's inverse-dynamics feedforward on the supervisor's commanded "
                   "motion (what lets the loop follow the watchdog's return to neutral); "
                   "'preset': the preset's control.feedforward")
@click.option("--spin", type=float, default=1.0, show_default=True,
              help="ms of busy wait before each tick's due time (the rest is time.sleep)")
@click.option("--realtime-priority", type=click.IntRange(1, 99), default=None,
              help="run the paced loop as SCHED_FIFO at this priority (Linux; needs root, "
                   "CAP_SYS_NICE or ulimit -r) [default: the normal scheduler]")
@click.option("--cpu", type=click.IntRange(0, None), default=None,
              help="pin the loop to this CPU [default: any]")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="output folder")
@engine_option
def live_command(scenario_path, preset, telemetry, telemetry_peer, rig, rig_bind, rig_wait, meshcat,
                 duration, soft_start, return_time, feedforward, spin, realtime_priority, cpu,
                 out_dir, engine):
    """Run the closed loop live: telemetry -> washout -> supervisor -> controller -> plant/rig.

    Writes what ``simulate`` writes (signals.npz/.csv, metrics.json, scenario.yaml) plus
    interventions.json (the safety supervisor's log) and ticks.npz (the pacing)."""
    from stewart_fapc.config import schema
    from stewart_fapc.live.diagram import build_live_loop
    from stewart_fapc.live.endpoints import UdpAddress, UdpEndpoint, is_loopback
    from stewart_fapc.live.rig import RigError, RigInterface
    from stewart_fapc.live.realtime import RealtimeError
    from stewart_fapc.live.runner import run_live
    from stewart_fapc.live.supervisor_law import SupervisorParams

    if not duration > 0:
        fail(ValueError(f"--duration: must be positive, got {duration}"))
    bind = _address(telemetry, "--telemetry")
    peer = _address(telemetry_peer, "--telemetry-peer") if telemetry_peer else None
    try:
        scenario = load_variant(scenario_path, None, None, preset, None, engine)
    except schema.ConfigError as error:
        fail(error)
    if feedforward != "preset":
        scenario.control.feedforward = feedforward
        if feedforward == "none" and scenario.control.payload_estimate.method != "none":
            fail(ValueError(f"--feedforward none: the preset's control.payload_estimate "
                            f"{scenario.control.payload_estimate.method!r} feeds the "
                            "feedforward; use --feedforward preset or inverse-dynamics"))
    endpoints = []
    try:
        receiver = UdpEndpoint(bind, peer)
        endpoints.append(receiver)
        interface, strokes = None, None
        if rig != "sim":
            rig_address = _address(rig, "--rig")
            if rig_bind is None and not is_loopback(rig_address):
                fail(ValueError(f"--rig {rig_address} is not a loopback address: give the local "
                                "address to use with --rig-bind udp://IP:0"))
            local = _address(rig_bind, "--rig-bind") if rig_bind else UdpAddress("127.0.0.1", 0)
            link = UdpEndpoint(local, rig_address)
            endpoints.append(link)
            g = scenario.geometry
            interface = RigInterface(link, scenario.control.period, (g.stroke_lower, g.stroke_upper),
                                     receive_wait=rig_wait * 1e-3)
            strokes = interface.connect()
        view = None
        if meshcat:
            from pydrake.geometry import StartMeshcat

            view = StartMeshcat()
            click.echo(f"meshcat: {view.web_url()}")
        params = SupervisorParams(period=scenario.control.period, soft_start_time=soft_start,
                                  return_time=return_time)
        loop = build_live_loop(scenario, receiver, rig=interface, meshcat=view, supervisor=params)
        click.echo(f"live: telemetry on {receiver.address}, rig {rig}, {duration:g} s, "
                   f"period {scenario.control.period * 1e3:g} ms")
        run = run_live(loop, duration, initial_stroke=strokes, spin=spin * 1e-3,
                       realtime_priority=realtime_priority, cpu=cpu)
    except (ValueError, RigError, OSError, RealtimeError) as error:
        fail(error)
    finally:
        for endpoint in endpoints:
            endpoint.close()
    paths = run.save(out_dir)
    m = run.result.metrics["live"]
    click.echo(f"{m['ticks']} ticks: lateness p50 {m['lateness_p50_ms']:.3f} ms, p99 "
               f"{m['lateness_p99_ms']:.3f} ms, max {m['lateness_max_ms']:.3f} ms, "
               f"{m['ticks_later_than_one_period']} later than one period; telemetry "
               f"{m['telemetry']['accepted']} accepted, "
               f"{sum(v for k, v in m['telemetry'].items() if k != 'accepted')} rejected; "
               f"{m['supervisor_interventions']} supervisor interventions")
    click.echo(f"wrote {', '.join(str(p) for p in paths.values())}")


@click.command("telemetry-replay")
@click.argument("drive")
@click.option("--to", "to", required=True, help=f"the live loop's telemetry address, {ADDRESS_HELP}")
@click.option("--rate", type=float, default=100.0, show_default=True, help="packets per s")
@click.option("--duration", type=float, default=None, help="s of the drive to send [all]")
@click.option("--from", "source", default=None, help="local address to send from [127.0.0.1, any port]")
def telemetry_replay_command(drive, to, rate, duration, source):
    """Replay a recorded drive (a vehicle CSV, or braking, lane-change, slalom) as telemetry."""
    from stewart_fapc.cueing.vehicle import VehicleDataError
    from stewart_fapc.live.replay import load_drive, replay

    target = _address(to, "--to")
    local = _address(source, "--from") if source else None
    try:
        motion = load_drive(drive)
        log = replay(motion, target, rate, duration, source=local)
    except (VehicleDataError, ValueError, OSError) as error:
        fail(error)
    click.echo(f"sent {len(log)} telemetry packets of {motion.name} to {target} at {rate:g} Hz")


@click.command("rig-sim")
@click.option("--listen", required=True, help=f"address to serve on, {ADDRESS_HELP}")
@click.option("--peer", default=None, help="accept commands only from this address "
                                           "[the first valid sender]")
@click.option("--scenario", "scenario_path", default=None, help=SCENARIO_HELP)
@click.option("--idle-timeout", type=float, default=10.0, show_default=True,
              help="stop after this many s without a valid command")
@click.option("--duration", type=float, default=None, help="stop after this many s [no limit]")
@click.option("--realtime-priority", type=click.IntRange(1, 99), default=None,
              help="run the simulated rig as SCHED_FIFO at this priority (Linux; needs root, "
                   "CAP_SYS_NICE or ulimit -r) [default: the normal scheduler]")
@click.option("--cpu", type=click.IntRange(0, None), default=None,
              help="pin the rig to this CPU [default: any]")
@engine_option
def rig_sim_command(listen, peer, scenario_path, idle_timeout, duration, realtime_priority, cpu,
                    engine):
    """Run the simulated platform behind the rig's UDP port set (for ``live --rig``)."""
    from stewart_fapc.config import schema
    from stewart_fapc.live.realtime import RealtimeError, realtime
    from stewart_fapc.live.rig_sim import SimulatedRig, serve

    address = _address(listen, "--listen")
    peer_address = _address(peer, "--peer") if peer else None
    try:
        scenario = load_variant(scenario_path, None, None, None, None, engine)
        rig = SimulatedRig(scenario)
        with realtime(realtime_priority, cpu):
            counts = serve(rig, address, peer_address, idle_timeout=idle_timeout,
                           duration=duration,
                           bound=lambda a: click.echo(f"rig-sim: listening on {a}", nl=True) or
                           click.get_text_stream("stdout").flush())
    except (schema.ConfigError, ValueError, OSError, RealtimeError) as error:
        fail(error)
    click.echo(f"rig-sim: {counts['accepted']} commands answered, "
               f"{sum(v for k, v in counts.items() if k != 'accepted')} rejected")


__all__ = ["live_command", "rig_sim_command", "telemetry_replay_command"]
