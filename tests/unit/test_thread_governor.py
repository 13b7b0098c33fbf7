"""The thread governor keeps a run at its fastest thread count and tries the others again."""

from types import SimpleNamespace

from sphswe_cli.simulation import ThreadGovernor


def drive(speed, blocks=200, block_core_s=0.25, block_wall_s=0.25, **kw):
    """Run the governor over ``blocks`` blocks; ``speed(threads)``: steps per core second.
    Returns the thread count of each block and the notes."""
    notes, counts = [], []
    now = [0.0]
    gov = ThreadGovernor(
        2, note=notes.append, set_threads=lambda n: None, clock=lambda: now[0], **kw
    )
    sim = SimpleNamespace(timers={"core_s": 0.0})
    step = 0
    gov(sim, SimpleNamespace(step=step))
    for _ in range(blocks):
        counts.append(gov.current)
        step += int(speed(gov.current) * block_core_s)
        sim.timers["core_s"] += block_core_s
        now[0] += block_wall_s
        gov(sim, SimpleNamespace(step=step))
    return counts, notes


def test_a_shared_machine_settles_on_one_thread_and_probes_two_again():
    counts, notes = drive(lambda t: {2: 400.0, 1: 1000.0}[t])
    assert counts[:2] == [2, 2]  # measures the default first (0.5 s of core time)
    late = counts[20:]
    assert late.count(1) > 0.9 * len(late)  # mostly one thread
    assert 2 in late  # but two are tried again (every 30 s)
    assert len(notes) == 1 and "1 thread(s)" in notes[0] and "0.40x" in notes[0]


def test_a_free_machine_keeps_its_threads():
    counts, notes = drive(lambda t: {2: 1900.0, 1: 1000.0}[t])
    late = counts[10:]
    assert late.count(2) > 0.9 * len(late) and 1 in late  # one thread probed, not kept
    assert notes == []


def test_one_thread_has_nothing_to_choose():
    gov = ThreadGovernor(1, set_threads=lambda n: (_ for _ in ()).throw(AssertionError))
    sim = SimpleNamespace(timers={"core_s": 0.0})
    for k in range(10):
        sim.timers["core_s"] += 1.0
        gov(sim, SimpleNamespace(step=10 * k))
    assert gov.current == 1
