// ReleaseThreadPlanner: RunTrial keeps one A* planner per thread, whose
// buffers are the size of the map (about 7 MB on Cumberland), and reuses
// it for the next trial on that thread: right for a worker's few trial
// threads, wrong for a server that runs a trial now and then on whichever
// of its hundreds of request threads serves the call (vigild's replays),
// where each such thread kept its own 7 MB for good. Such a caller frees
// the calling thread's planner when its trial is done.
#pragma once

namespace vigil {

void ReleaseThreadPlanner();

}  // namespace vigil
