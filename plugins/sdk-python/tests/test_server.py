"""The conversation, in-process: run() over byte streams, every answer and its order."""

import contextlib
import io
import unittest

import support  # noqa: F401
from fixture_plugin import Fixture
from vlnbound_plugin import Navigator, Param, Planner, Vocabulary, go, need_plan, run
from vlnbound_plugin.framing import read_frame, write_frame
from vlnbound_plugin.testing import episode_context, navigator_input, perception_input, planner_input, scene_object

HELLO = {"type": "hello", "protocol": 1, "host": "vlnbound", "version": "0.1.0", "encodings": ["json", "postcard"]}


def converse(cls, messages):
    """Runs `cls` over `messages` (headers, or (header, payload)); returns the exit status and
    every message the plugin wrote."""
    inp = io.BytesIO()
    for m in messages:
        header, payload = m if isinstance(m, tuple) else (m, b"")
        write_frame(inp, header, payload)
    inp.seek(0)
    out = io.BytesIO()
    code = run(cls, inp, out)
    out.seek(0)
    answers = []
    while True:
        f = read_frame(out)
        if f is None:
            return code, answers
        answers.append(f[0])


def call(method, request):
    return {"type": "call", "method": method, "request": request}


CREATE = {"type": "create", "params": {}, "features": ["process-protocol", "blobs"]}


class Counter(Planner):
    """Moves to the first candidate `n` times, then stops; returns a bare decision."""

    name = "counter"
    params = [Param("n", "integer", 1, "Moves.")]

    def reset(self, ctx):
        self.moves = 0

    def plan(self, input):
        self.moves += 1
        if self.moves > self.config["n"]:
            return "Stop"
        return go("move_to", target_viewpoint=input["candidates"][0]["viewpoint"])


class Echo(Navigator):
    name = "echo"

    def step(self, input):
        return need_plan("start") if input["subgoal"] is None else "Arrived"


class Lower(Vocabulary):
    name = "lower"

    def map(self, vocabulary, label):
        return None if label == "wall" else (3 if label == "bad" else label.lower())


class ConversationTests(unittest.TestCase):
    def test_hello_describe_create_calls_shutdown(self):
        code, a = converse(Counter, [HELLO, {"type": "describe"}, dict(CREATE, params={"n": 1}),
                                     call("reset", episode_context()), call("plan", planner_input()),
                                     call("plan", planner_input()), {"type": "shutdown"}, HELLO])
        self.assertEqual(code, 0)
        self.assertEqual(a[0], {"type": "hello", "protocol": 1, "encoding": "json", "sdk": "vlnbound-python",
                                "version": "0.1.0"})
        self.assertEqual(a[1]["value"]["kind"], "planner")
        self.assertEqual(a[1]["value"]["manifest"]["params"], [{"name": "n", "type": "integer", "default": 1,
                                                                "doc": "Moves."}])
        self.assertEqual(a[2:4], [{"type": "ok", "value": None}] * 2)
        self.assertEqual(a[4]["value"]["decision"]["Go"]["target_viewpoint"], "v1")
        self.assertEqual(a[4]["value"]["usage"]["llm_calls"], 0)  # a bare decision gets zero usage
        self.assertEqual(a[5]["value"]["decision"], "Stop")
        self.assertEqual(a[6], {"type": "ok", "value": None})
        self.assertEqual(len(a), 7)  # nothing after shutdown

    def test_end_of_input_is_shutdown(self):
        code, a = converse(Counter, [HELLO])
        self.assertEqual((code, len(a)), (0, 1))

    def test_out_of_order_and_unknown_messages_are_bad_requests(self):
        _, a = converse(Counter, [{"type": "describe"}, HELLO, call("plan", planner_input()), CREATE, CREATE,
                                  {"type": "frobnicate"}, {"type": "call", "method": "plan"},
                                  call("observe", {}), {"type": "shutdown"}])
        statuses = [(x.get("status"), x.get("message")) for x in a]
        self.assertEqual(statuses[0], ("bad_request", "`describe` before hello"))
        self.assertEqual(statuses[2], ("bad_request", "`plan` before create"))
        self.assertEqual(a[3]["type"], "ok")
        self.assertEqual(statuses[4], ("bad_request", "create came twice"))
        self.assertEqual(statuses[5], ("bad_request", "unknown message type `frobnicate`"))
        self.assertEqual(statuses[6][0], "bad_request")
        self.assertEqual(statuses[7], ("bad_method", "a planner has no method `observe`"))

    def test_bad_parameters_are_module_errors_and_the_process_goes_on(self):
        _, a = converse(Fixture, [HELLO, dict(CREATE, params={"kep": 1}), dict(CREATE, params={"keep": -1}),
                                  dict(CREATE, params={"keep": "3"}), dict(CREATE, params={"keep": 1}),
                                  {"type": "shutdown"}])
        errors = [x["error"] for x in a[1:4]]
        self.assertTrue(all(x["type"] == "error" and x["status"] == "module" for x in a[1:4]))
        self.assertEqual([e["kind"] for e in errors], ["BadParameters"] * 3)
        self.assertIn("plugin `py-fixture`: unknown parameter `kep`", errors[0]["message"])
        self.assertEqual(errors[1]["message"], "plugin `py-fixture`: parameter `keep`: must not be negative")
        self.assertIn("parameter `keep`: expected an integer, got a string", errors[2]["message"])
        self.assertEqual(a[4], {"type": "ok", "value": None})

    def test_module_errors_panics_and_unencodable_answers_leave_the_process_serving(self):
        inp = perception_input(ideal=[scene_object("1", "chair", [1, 0, 0.5])])
        msgs = [HELLO, CREATE]
        for mode in ("fail", "panic", "nan", "panic-reset", "fine"):
            msgs += [call("reset", episode_context(mode)), call("observe", {"Full": inp})]
        _, a = converse(Fixture, msgs + [{"type": "shutdown"}])
        a = [x for x in a if x["type"] != "log"]
        fail, panic, nan, panic_reset, fine = a[3], a[5], a[7], a[8], a[11]
        self.assertEqual(fail["error"], {"kind": "Failed", "message": "plugin `py-fixture`: asked to fail"})
        self.assertEqual(panic["status"], "panic")
        self.assertIn("Traceback", panic["message"])
        self.assertIn("ZeroDivisionError: boom in observe", panic["message"])
        self.assertEqual((nan["status"], nan["error"]["kind"]), ("module", "Failed"))
        self.assertIn("cannot be encoded as JSON", nan["error"]["message"])
        self.assertIn("RuntimeError: boom in reset", panic_reset["message"])
        self.assertEqual(fine["value"]["detections"][0]["object_id"], "1")
        self.assertEqual(a[-1], {"type": "ok", "value": None})

    def test_logs_come_before_the_answer(self):
        _, a = converse(Fixture, [HELLO, CREATE, call("reset", episode_context(instr_id="9_1"))])
        self.assertEqual(a[2], {"type": "log", "level": "info", "message": "reset 9_1"})
        self.assertEqual(a[3], {"type": "ok", "value": None})

    def test_navigator_and_vocabulary_calls(self):
        _, a = converse(Echo, [HELLO, CREATE, call("step", navigator_input()),
                               call("step", navigator_input(subgoal={"skill": "move_to"}))])
        self.assertEqual([x["value"] for x in a[2:]], [{"NeedPlan": "start"}, "Arrived"])
        _, a = converse(Lower, [HELLO, CREATE, call("map", {"vocabulary": "scannet20", "label": "Chair"}),
                                call("map", {"vocabulary": "scannet20", "label": "wall"}),
                                call("map", {"vocabulary": "scannet20", "label": "bad"}),
                                call("map", {"label": "x"}), call("reset", {})])
        self.assertEqual(a[2:4], [{"type": "ok", "value": "chair"}, {"type": "ok", "value": None}])
        self.assertEqual(a[4]["status"], "panic")  # map returned an integer
        self.assertEqual(a[5]["status"], "bad_request")
        self.assertEqual(a[6]["status"], "bad_method")

    def test_a_newer_host_gets_our_version_back(self):
        with contextlib.redirect_stderr(io.StringIO()) as err:
            _, a = converse(Counter, [dict(HELLO, protocol=2)])
        self.assertEqual(a[0]["protocol"], 1)
        self.assertIn("the host speaks protocol 2, this SDK (0.1.0) speaks 1", err.getvalue())

    def test_a_broken_stream_is_a_protocol_error_and_exit_status_1(self):
        with contextlib.redirect_stderr(io.StringIO()) as err:
            self.assertEqual(run(Counter, io.BytesIO(b"\x05\x00\x00\x00\x00\x00\x00\x00[1,2]"), io.BytesIO()), 1)
            self.assertEqual(run(Counter, io.BytesIO(b"\x05\x00"), io.BytesIO()), 1)
        self.assertIn("protocol error: a header that is not a JSON object", err.getvalue())
        self.assertIn("inside a frame (prefix: 2 of 8 bytes)", err.getvalue())

    def test_a_bad_manifest_fails_before_the_hello(self):
        class Bad(Planner):
            name = "Bad"

        with self.assertRaisesRegex(ValueError, "plugin name `Bad`"):
            run(Bad, io.BytesIO(), io.BytesIO())
        with self.assertRaises(TypeError):
            run(object, io.BytesIO(), io.BytesIO())


if __name__ == "__main__":
    unittest.main()
