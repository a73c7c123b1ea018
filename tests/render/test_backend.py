"""Drawing a figure never switches the caller's matplotlib backend (a notebook keeps its inline plots)."""

import subprocess
import sys


def test_figures_leave_the_backend_alone(tmp_path):
    code = (
        "import matplotlib\n"
        "matplotlib.use('svg')\n"
        "from ictus.simulate import simulate\n"
        "from ictus.preprocess import preprocess\n"
        "from ictus.learn.generaliser import KeypointGeneraliser\n"
        "from ictus.render.preprocess_figures import plot_gestures, plot_models\n"
        "from ictus.render.learn_figures import write_report\n"
        "from ictus.render.heatmap import plot_heatmap\n"
        "g = preprocess(simulate(model=1, n_bars=8, random_state=0).recording)\n"
        f"plot_gestures(g, {str(tmp_path / 'a.png')!r})\n"
        f"plot_models({str(tmp_path / 'm.png')!r})\n"
        "est = KeypointGeneraliser(random_state=0).fit(g)\n"
        f"write_report(est, g, {str(tmp_path / 'r')!r})\n"
        "plot_heatmap(g)\n"
        "print(matplotlib.get_backend())\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "svg"
