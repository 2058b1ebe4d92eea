#pragma once
// The control socket: a Unix domain stream socket (mode 0660 by default) speaking the line
// protocol of control_protocol.h with one JSON answer line per line received.
//
// Runs on the service thread, never on the control thread: poll_once() waits (poll()) on the
// listening socket, the clients and one extra descriptor (the signal fd), then handles what is
// ready without blocking. Commands go to the control thread through an rt::SpscQueue; `status`
// is answered from the newest rt::Mailbox snapshot the control thread published. A full queue
// answers "busy" and changes nothing. Memory per client is bounded (line and output limits); a
// client that does not read its answers is dropped rather than waited for.
// Not real-time safe (allocates, does I/O) — by design, it is the service side.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/common/expected.h"
#include "core/service/control_protocol.h"
#include "core/service/service_status.h"
#include "rt/mailbox.h"
#include "rt/spsc_queue.h"

namespace incline::core::service {

struct ControlServerOptions {
  std::string socket_path = "/run/incline/control.sock";
  unsigned socket_mode = 0660;           ///< owner and group may connect
  std::size_t max_clients = 8;           ///< more connections get an error line and are closed
  std::size_t max_line_bytes = 256;      ///< a longer line is answered with too_long
  std::size_t max_output_bytes = 65536;  ///< unread answers beyond this drop the client
};

struct ControlServerStats {
  std::uint64_t lines = 0;
  std::uint64_t errors = 0;    ///< malformed lines
  std::uint64_t commands = 0;  ///< goal/cancel/stop handed to the control thread
  std::uint64_t busy = 0;      ///< refused: command queue full
  std::uint64_t status_requests = 0;
  std::uint64_t clients_accepted = 0;
  std::uint64_t clients_refused = 0;  ///< over max_clients
  std::uint64_t clients_dropped = 0;  ///< too slow to read their answers, or an I/O error
};

/// The `status` answer's "status" object (keys in a fixed, readable order). Not real-time safe.
nlohmann::ordered_json status_json(const ServiceStatus& s);

class ControlServer {
 public:
  using CommandQueue = rt::SpscQueue<ControlCommand>;
  using StatusMailbox = rt::Mailbox<ServiceStatus>;

  /// Binds and listens. A stale socket file (nobody listening) is replaced; a live one (another
  /// incline) or a non-socket file at the path is an error naming the path. The server is the
  /// producer of `commands` and the reader of `status`; both must outlive it.
  static Expected<std::unique_ptr<ControlServer>> open(const ControlServerOptions& options,
                                                       CommandQueue& commands,
                                                       StatusMailbox& status);
  ~ControlServer();  ///< closes every socket and removes the socket file
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  struct PollResult {
    bool extra_ready = false;  ///< `extra_fd` is readable
    int events = 0;            ///< descriptors that had something
  };
  /// Waits up to `timeout_ms` (-1: forever) and handles everything ready. `extra_fd` (>= 0) is
  /// polled too, for the caller to read (e.g. SignalWatcher::fd()).
  PollResult poll_once(int timeout_ms, int extra_fd = -1);

  [[nodiscard]] std::size_t client_count() const noexcept { return clients_.size(); }
  [[nodiscard]] const ControlServerStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const std::string& path() const noexcept { return options_.socket_path; }

 private:
  struct Client {
    int fd = -1;
    std::string in;
    std::string out;
    bool overlong = false;  // discarding the rest of a too-long line
    bool closing = false;   // peer closed: flush what we can, then close
  };
  ControlServer(const ControlServerOptions& options, int listen_fd, CommandQueue& commands,
                StatusMailbox& status);
  void accept_clients();
  bool read_client(Client& c);   // false: close it
  bool flush_client(Client& c);  // false: close it
  void handle_line(Client& c, std::string_view line, bool overlong);
  void answer(Client& c, const nlohmann::ordered_json& j);

  ControlServerOptions options_;
  int listen_fd_ = -1;
  CommandQueue& commands_;
  StatusMailbox& status_;
  std::vector<std::unique_ptr<Client>> clients_;
  std::uint32_t next_id_ = 1;
  ControlServerStats stats_;
};

}  // namespace incline::core::service
