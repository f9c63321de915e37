// What the server suites share: a server on 127.0.0.1 (an ephemeral port) in this process, and
// a snapshot of an atlas's files to show that a request changed nothing.
#pragma once

#include <httplib.h>

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <thread>

#include "atlas/core/hash.h"
#include "atlas/server/server.h"
#include "support/test_support.h"

namespace cryoatlas::test {

/// An AtlasServer on `atlas`, serving on its own thread until destroyed.
class Served {
public:
    explicit Served(const fs::path& atlas, server::ServerOptions o = {}) {
        o.atlas = atlas;
        o.port = 0;
        mServer = std::make_unique<server::AtlasServer>(o);
        mPort = mServer->bind();
        mThread = std::thread([this] { mServer->serve(); });
    }
    ~Served() {
        mServer->stop();
        mThread.join();
    }
    httplib::Client client() const {
        httplib::Client c("127.0.0.1", mPort);
        c.set_read_timeout(60, 0);
        return c;
    }
    int port() const { return mPort; }

private:
    std::unique_ptr<server::AtlasServer> mServer;
    std::thread mThread;
    int mPort = 0;
};

}  // namespace cryoatlas::test
