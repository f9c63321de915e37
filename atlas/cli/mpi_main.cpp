// cryoatlas-mpi: the commands that the processes of an MPI job share, for sources larger than
// one machine (docs/scale.md). `mpirun -np N cryoatlas-mpi commit ATLAS --recipe R --name NAME
// [--slabs S]` runs the recipe by slabs of S slices (64 by default), z cut into one part per
// process; rank 0 writes the blob and alone appends the version, the same version that
// `cryoatlas commit` records. `mpirun -np N cryoatlas-mpi render ATLAS ...` (the options of
// `cryoatlas render`, without --path) traces one part of z per process and rank 0 composites and
// writes the image that `cryoatlas render` writes (render/render_across.h). Every process must
// see the atlas's directory. Only rank 0 prints.
// Built with CRYOATLAS_WITH_MPI.
#include <iostream>
#include <optional>

#include "atlas/cli/command_line.h"
#include "atlas/core/error.h"
#include "atlas/mpi/mpi_ranks.h"

int main(int argc, char** argv) {
    using namespace cryoatlas;
    std::optional<mpi::MpiSession> session;
    try {
        session.emplace(&argc, &argv);
    } catch (const Error& e) {
        std::cerr << "cryoatlas: error: " << e.what() << '\n';
        return 1;
    }
    cli::Context ctx;
    ctx.ranks = &session->ranks();
    CLI::App app;
    cli::configureApp(app);
    app.name("cryoatlas-mpi");
    cli::addCommitCommand(app, ctx);
    cli::addRenderCommand(app, ctx);
    return cli::runCommandLine(app, ctx, argc, argv);
}
