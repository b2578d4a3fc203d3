// render(): one RenderSession built and rendered once (host/render.h).
#include "host/render.h"
#include "host/render_region.h"
#include "session/render_session.h"

namespace sdf {

Image render(const Scene& scene, const RenderSettings& settings, const DisplacementParams& displacement,
             const RenderCallbacks& callbacks) {
  render_rect(settings);  // a bad region fails before the build, not after
  RenderSession session(scene, settings, displacement, callbacks);
  return session.render(settings, callbacks);
}

Image render(const Scene& scene, const RenderSettings& settings, const DisplacementParams& displacement,
             const ProgressCallback& progress) {
  RenderCallbacks callbacks;
  if (progress) callbacks.progress = [&progress](float fraction, RenderPhase) { return progress(fraction); };
  return render(scene, settings, displacement, callbacks);
}

}  // namespace sdf
