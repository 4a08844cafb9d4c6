import numpy as np

from hrsf_drake.systems.protective_stop_hold import ProtectiveStopHold


def _update(system, context):
    update = system.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(update.get_vector().CopyToVector())


def test_passes_the_reference_until_the_stop_then_holds_the_stop_pose():
    hold = ProtectiveStopHold(2, 0.001)
    context = hold.CreateDefaultContext()
    hold.GetInputPort("desired_state").FixValue(context, [1.0, 2.0, 0.5, 0.5])
    hold.GetInputPort("desired_acceleration").FixValue(context, [3.0, 4.0])
    hold.GetInputPort("measured_state").FixValue(context, [0.9, 1.9, 0.4, 0.4])
    hold.GetInputPort("stop").FixValue(context, [0.0])
    _update(hold, context)
    np.testing.assert_array_equal(hold.GetOutputPort("held_state").Eval(context), [1, 2, 0.5, 0.5])
    np.testing.assert_array_equal(hold.GetOutputPort("held_acceleration").Eval(context), [3, 4])
    hold.GetInputPort("stop").FixValue(context, [1.0])
    _update(hold, context)
    hold.GetInputPort("measured_state").FixValue(context, [0.0, 0.0, 0.0, 0.0])
    _update(hold, context)  # later measurements do not move the held pose
    np.testing.assert_array_equal(hold.GetOutputPort("held_state").Eval(context), [0.9, 1.9, 0, 0])
    np.testing.assert_array_equal(hold.GetOutputPort("held_acceleration").Eval(context), [0, 0])
    assert hold.GetOutputPort("stopped").Eval(context)[0] == 1.0
