from armsight.robot.servo_bus import DeviatedServoBus, ServoBus


class _Bus:
    """A bus whose servos are where they were last told to go."""

    def __init__(self) -> None:
        self.at: dict[int, int] = {}
        self.stopped = False

    def move(self, duration_s, targets):
        self.at.update(dict(targets))

    def read_positions(self, servo_ids):
        return {s: self.at[s] for s in servo_ids}

    def stop(self):
        self.stopped = True


def test_deviations_go_onto_commands_and_off_read_backs():
    inner = _Bus()
    bus = DeviatedServoBus(inner, {1: 7, 2: -4})
    assert isinstance(bus, ServoBus)
    bus.move(1.0, [(1, 500), (2, 300), (3, 200), (10, 998)])
    assert inner.at == {1: 507, 2: 296, 3: 200, 10: 998}
    assert bus.read_positions([1, 2, 3]) == {1: 500, 2: 300, 3: 200}
    bus.move(1.0, [(1, 998), (2, 2)])  # the sent pulse stays inside 0..1000
    assert inner.at[1] == 1000 and inner.at[2] == 0
    bus.stop()
    assert inner.stopped
