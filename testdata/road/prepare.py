import os, csv, glob
from PIL import Image
import numpy as np
SRC='/work/shared/data/road'; DST='/work/wt/road/testdata/road'
os.makedirs(DST+'/yud', exist_ok=True)
ids=sorted(os.path.basename(d) for d in glob.glob(SRC+'/york_urban_train/P*'))
for i in ids:
    im=Image.open(f'{SRC}/york_urban_train/{i}/{i}.jpg').convert('RGB').resize((320,240), Image.LANCZOS)
    im.save(f'{DST}/yud/{i}.jpg', quality=85)
rows=[r for r in csv.reader(open(SRC+'/york_urban_train/gt_vps_train_split.csv')) if r and not r[0].startswith('#')]
hdr=rows[0]
with open(DST+'/yud/gt_vps_320x240.csv','w') as f:
    f.write('# YUD ground-truth VPs scaled by 0.5 to the 320x240 copies: x = 0.5*x_px, y = 0.5*y_px (pixel-corner convention as the source); f = 337.459 px; pp = (153.776, 125.727) px\n')
    f.write('image,vp_index,dx,dy,dz,x_px,y_px\n')
    for r in rows[1:]:
        d=dict(zip(hdr,r))
        if d['kind']!='gt': continue
        f.write(f"{d['image']},{d['vp_index']},{d['dx']},{d['dy']},{d['dz']},{float(d['x_px'])*0.5:.3f},{float(d['y_px'])*0.5:.3f}\n")
# CamVid: 15 frames (every other one of the 30), 320x240 JPEG, road mask PNG (label 3 -> 255) nearest.
os.makedirs(DST+'/camvid', exist_ok=True)
cv=sorted(os.listdir(SRC+'/camvid_segnet_subset/test'))[::2]
for n in cv:
    im=Image.open(f'{SRC}/camvid_segnet_subset/test/{n}').convert('RGB').resize((320,240), Image.LANCZOS)
    im.save(f'{DST}/camvid/{n[:-4]}.jpg', quality=85)
    lab=np.array(Image.open(f'{SRC}/camvid_segnet_subset/testannot/{n}'))
    m=Image.fromarray(((lab==3)*255).astype(np.uint8)).resize((320,240), Image.NEAREST).convert('1')
    m.save(f'{DST}/camvid/{n[:-4]}_road.png', optimize=True)
# CamVid held-out split: the other 15 frames (odd positions), same processing, for the
# real-data tests' held-out figures.
os.makedirs(DST+'/camvid_holdout', exist_ok=True)
for n in sorted(os.listdir(SRC+'/camvid_segnet_subset/test'))[1::2]:
    im=Image.open(f'{SRC}/camvid_segnet_subset/test/{n}').convert('RGB').resize((320,240), Image.LANCZOS)
    im.save(f'{DST}/camvid_holdout/{n[:-4]}.jpg', quality=85)
    lab=np.array(Image.open(f'{SRC}/camvid_segnet_subset/testannot/{n}'))
    m=Image.fromarray(((lab==3)*255).astype(np.uint8)).resize((320,240), Image.NEAREST).convert('1')
    m.save(f'{DST}/camvid_holdout/{n[:-4]}_road.png', optimize=True)
# KITTI: 5 frames, 1242x375 -> 620x187 -> center crop? keep full width resized to 496x150.
os.makedirs(DST+'/kitti', exist_ok=True)
for p in sorted(glob.glob(SRC+'/kitti_road_um_lane_subset/image_2/*.png')):
    n=os.path.basename(p)[:-4]
    im=Image.open(p).convert('RGB').resize((496,150), Image.LANCZOS)
    im.save(f'{DST}/kitti/{n}.jpg', quality=85)
    g=glob.glob(SRC+'/kitti_road_um_lane_subset/gt_image_2/*'+n.split('_')[1]+'*')
    gt=np.array(Image.open(g[0]).convert('RGB'))
    lane=(gt[:,:,0]>128)&(gt[:,:,2]>128)
    Image.fromarray((lane*255).astype(np.uint8)).resize((496,150), Image.NEAREST).convert('1').save(f'{DST}/kitti/{n}_lane.png', optimize=True)
print('ok')
