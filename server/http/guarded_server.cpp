// cpp-httplib below its public API (guarded_server.h says what and why).
#include "guarded_server.h"

#include <type_traits>
#include <utility>

namespace sandpile {
namespace {

// httplib's accepting loop hands each socket to its task queue; this one runs the hand-off at
// once on the accepting thread, and the hand-off (process_and_close_socket, overridden) gives
// the socket to on_accept. Our threads, not httplib's, serve it.
class InlineQueue final : public httplib::TaskQueue {
 public:
  void enqueue(std::function<void()> fn) override { fn(); }
  void shutdown() override {}
};

}  // namespace

GuardedServer::GuardedServer(std::function<void(socket_t)> on_accept) : on_accept_(std::move(on_accept)) {
  new_task_queue = [] { return new InlineQueue; };
}

bool GuardedServer::serveRequest(httplib::Stream& stream, bool close_connection, bool& connection_closed) {
  // The member we call, with the signature of cpp-httplib 0.11 (a change fails the build here).
  static_assert(std::is_same_v<decltype(&GuardedServer::process_request),
                               bool (httplib::Server::*)(httplib::Stream&, bool, bool&,
                                                         const std::function<void(httplib::Request&)>&)>);
  return process_request(stream, close_connection, connection_closed,
                         [](httplib::Request& req) { req.ranges.clear(); });
}

bool GuardedServer::process_and_close_socket(socket_t sock) {
  on_accept_(sock);
  return true;
}

}  // namespace sandpile
