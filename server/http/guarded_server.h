// The one place where the server uses cpp-httplib below its public API (issue 32, item 4).
// http_api.cpp uses the public API only: the pre-routing, error, exception, Expect:
// 100-continue and logger handlers, Post with a content reader, set_payload_max_length, the
// timeouts, set_socket_options, bind_to_port / listen_after_bind / stop.
//
// Two things cpp-httplib 0.11 offers no public way to do, and that the connection handling
// (connection_pool.h) and its protections need:
//
// - Taking an accepted socket away from httplib. Its accept loop runs, for each socket, a
//   closure that serves the whole keep-alive life of the connection on one task-queue thread
//   (so a few idle or slow clients hold every thread: issue 13, finding 8). A public TaskQueue
//   (new_task_queue) receives only that closure: it can neither see the socket nor refuse it
//   (enqueue returns void). The private virtual process_and_close_socket(sock) is what the
//   closure calls (its own version serves and closes the socket); overridden, it hands the
//   socket to on_accept, and httplib never touches it again. The task queue runs the closure
//   at once, on the accepting thread.
// - Serving one request over a stream of ours. The protected process_request(stream, ...) reads
//   one request from any httplib::Stream, routes it and writes the response. Over our stream a
//   request's reads share one deadline (httplib's read timeout is per read, so a client that
//   sends one byte a second is never cut off), and the watcher, not httplib, holds connections
//   between requests. Its setup_request callback, which runs after the headers are parsed and
//   before routing, is also the only place where the parsed byte ranges can be dropped (the
//   pre-routing handler gets a const Request, and httplib would otherwise write one copy of the
//   body per range after our handler: finding 5).
//
// tests/guarded_server_test.cpp pins what this relies on: the override is called once per
// accepted connection, on the accepting thread, with the socket left open; process_request
// reads exactly one request (no body the pre-routing handler did not ask for), runs
// setup_request before the handlers, and writes "Connection: close" when asked to. The
// signatures are checked at compile time (override, and a static_assert in the .cpp).
#pragma once

#include <httplib.h>

#include <functional>

namespace sandpile {

class GuardedServer final : public httplib::Server {
 public:
  // on_accept gets every accepted socket, on the accepting thread, and owns it from then on.
  explicit GuardedServer(std::function<void(socket_t)> on_accept);

  // Serves one request read from stream: routed through this server's handlers, the response
  // written to stream, with "Connection: close" when close_connection. Byte ranges are dropped
  // before routing (the handlers serve Range themselves). connection_closed is set when the
  // client asked to close (Connection: close, HTTP/1.0). False when no request could be read
  // or the response could not be written.
  bool serveRequest(httplib::Stream& stream, bool close_connection, bool& connection_closed);

 private:
  bool process_and_close_socket(socket_t sock) override;

  std::function<void(socket_t)> on_accept_;
};

}  // namespace sandpile
