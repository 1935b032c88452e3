// PlaceTranslation (placement.h).
#include "core/style/placement.h"

#include "core/motion/resample.h"
#include "core/skeleton/bones.h"
#include "core/skeleton/contacts.h"
#include "core/skeleton/unify.h"

namespace toonstyle::style {

PlacedClip PlaceTranslation(const Eigen::MatrixXd& templ, const Eigen::MatrixXd& source,
                            const Eigen::MatrixXd& source_root, double fps) {
  PlacedClip out;
  const BodyProportion body = TemplateProportion();
  out.points = ClampBoneLengths(templ, body);
  const int n = static_cast<int>(templ.rows());
  const Eigen::MatrixXd src = source.rows() == n ? source : motion::ResampleLinear(source, n);
  const Eigen::MatrixXd src_root =
      source_root.rows() == 0  ? Eigen::MatrixXd(Eigen::MatrixXd::Zero(n, 2))
      : source_root.rows() == n ? source_root
                                : motion::ResampleLinear(source_root, n);
  const double height = StandingHeight(body);
  out.root = KeepContactsRoot(out.points, src, src_root, fps, height);
  out.points = KeepFootClearance(out.points, out.root, src, src_root, fps, height);
  return out;
}

}  // namespace toonstyle::style
